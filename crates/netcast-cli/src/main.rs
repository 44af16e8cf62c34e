//! `netcast`: reproduce the paper and fly your own tether nets from the command line.
//!
//! A thin layer over `netcast-io`: it parses the arguments (clap), sets up the
//! thread pool and the progress bars, runs the cases (in parallel where there are
//! several), and turns every failure into one message and a non-zero exit.
//!
//! The doc comments of the arguments are clap's help text, written for a terminal:
//! their `[section]` and `<file>` are TOML and placeholders, not rustdoc links or
//! HTML.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use clap::{Args, Parser, Subcommand};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use netcast_core::batch::Lanes;
use netcast_core::estimate::Estimate;
use netcast_core::Scenario;
use netcast_io::ensemble::{self, Ensemble};
use netcast_io::{case, figures, keys, replay, report, scenario_file, CaseResult, Error, Staging};
use rayon::prelude::*;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Simulate the deployment of a space tether net with tear belts and a tether brake.
#[derive(Parser)]
#[command(name = "netcast", version, propagate_version = true)]
struct Cli {
    /// Print nothing but errors and warnings (no table, no progress bar; a warning, such as a run estimated too large for this machine, is still printed).
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Worker threads of the pool that runs the cases in parallel and splits the force
    /// passes of large nets, 1 to 1024 (default: one per core). Results do not depend on it.
    #[arg(long, global = true, value_name = "N", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=netcast_study::cli::MAX_THREADS as i64))]
    threads: Option<u16>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the reference scenario in four cases (no-control, belts, brake, both) and compare them.
    Paper(PaperArgs),
    /// Run one scenario (the reference when no file is given).
    Run(RunArgs),
    /// Run several scenarios and set them side by side.
    Compare(CompareArgs),
    /// Write the full default scenario as commented TOML, to start from.
    Scenario(ScenarioArgs),
    /// Validate a scenario file without running it.
    Check(CheckArgs),
    /// Measure speed and memory at the standard net sizes, and the paper comparison's wall time.
    Bench(BenchArgs),
    /// Run a design-study sweep from a plan (lists, ranges, Latin hypercube, Sobol, Monte
    /// Carlo; see docs/design-study.md); `netcast sweep merge DIR... --out DIR` joins shards.
    Sweep(SweepArgs),
    /// Optimise the controls of a plan with NSGA-II (multi-objective, with constraints).
    Optimize(OptimizeArgs),
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
struct SweepArgs {
    #[command(subcommand)]
    merge: Option<SweepCommand>,
    /// Study plan (TOML).
    #[arg(required = true)]
    plan: Option<PathBuf>,
    /// Output folder; the same command again resumes it, skipping the runs it has.
    #[arg(long, value_name = "DIR", required = true)]
    out: Option<PathBuf>,
    /// Run only slice K of N (runs i with i mod N = K - 1), e.g. --shard 3/16; `auto`
    /// reads K and N from a SLURM job array (SLURM_ARRAY_TASK_ID, 1-N), `auto/N` takes
    /// K from SLURM_ARRAY_TASK_ID or a Kubernetes JOB_COMPLETION_INDEX (0-based) and N
    /// as given (docs/cluster.md).
    #[arg(long, value_name = "K/N|auto|auto/N")]
    shard: Option<String>,
    #[command(flatten)]
    study: StudyOptions,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the slices of a sweep (folders of --shard K/N runs) into the whole study.
    Merge {
        /// The slice folders.
        #[arg(required = true, num_args = 1..)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Write no figures.
        #[arg(long)]
        no_figures: bool,
    },
}

#[derive(Args)]
struct StudyOptions {
    /// Run at most N new runs, then stop (exit code 3; the same command goes on).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    limit: Option<usize>,
    /// Write no figures.
    #[arg(long)]
    no_figures: bool,
    /// Flights per SIMD batch: auto, 1, 2, 4 or 8 (the results are the same bits at every width).
    #[arg(long, value_name = "L", default_value = "auto", value_parser = netcast_core::batch::Lanes::parse)]
    lanes: netcast_core::batch::Lanes,
}

#[derive(Args)]
struct OptimizeArgs {
    /// Study plan (TOML) with [[variable]], [[objective]] and [optimizer].
    plan: PathBuf,
    /// Output folder; the same command again resumes it.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Refused: an optimisation runs on one node, each generation bred from the one
    /// before (docs/cluster.md); give it every core of the node with --threads.
    #[arg(long, value_name = "K/N|auto")]
    shard: Option<String>,
    #[command(flatten)]
    study: StudyOptions,
}

#[derive(Args)]
struct BenchArgs {
    /// Print one JSON object instead of the table (with --quiet too: it is the result asked for).
    #[arg(long)]
    json: bool,
    /// Nodes per edge of the nets to time (comma-separated).
    #[arg(long, value_delimiter = ',', default_value = "10,50,100,200", allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(2..=1000))]
    sizes: Vec<u16>,
    /// Wall time to step each size for, s, in (0, 3600].
    #[arg(long, default_value = "2", allow_negative_numbers = true, value_parser = bench_seconds)]
    seconds: f64,
    /// Step each size exactly K times instead of for --seconds: the same work, and the
    /// same peak memory, on every machine.
    #[arg(long, value_name = "K", conflicts_with = "seconds", allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Skip the 4-case paper comparison (some 10 s of CPU).
    #[arg(long)]
    no_paper: bool,
    /// Measure everything this many times, the sizes in turn, and report medians.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = clap::value_parser!(u16).range(1..=100))]
    rounds: u16,
    /// Also time each size on one thread in every round, and report the median ratio.
    #[arg(long)]
    against_one_thread: bool,
    /// Lane width of the batched measurements (the ensemble's and the paper
    /// comparison's): auto, 1, 2, 4 or 8 [default: auto].
    #[arg(long, value_name = "L", value_parser = netcast_core::batch::Lanes::parse)]
    lanes: Option<netcast_core::batch::Lanes>,
    /// Reference flights of the ensemble measurement, batched and alone (0: none; at
    /// most 100000, as --ensemble).
    #[arg(long, value_name = "K", default_value = "16", value_parser = parse_bench_flights, allow_hyphen_values = true)]
    ensemble_flights: usize,
    /// Simulated duration of each ensemble flight, s [default: 1].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = positive_seconds)]
    ensemble_duration: Option<f64>,
}

/// `bench --seconds`: a wall time in (0, 3600] s.
fn bench_seconds(s: &str) -> Result<f64, String> {
    seconds_up_to(s, 3600.0)
}

/// A simulated duration in (0, 10000] s.
fn positive_seconds(s: &str) -> Result<f64, String> {
    seconds_up_to(s, 1e4)
}

/// A finite number of seconds in (0, `most`].
fn seconds_up_to(s: &str, most: f64) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x <= most => Ok(x),
        _ => Err(format!("`{s}`: allowed a number of seconds in (0, {most}]")),
    }
}

#[derive(Args)]
struct Overrides {
    /// Override a scenario key by its dotted path, e.g. --set net.nodes_per_edge=20 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Args)]
struct PaperArgs {
    /// Output folder (replaced at the end of a successful run).
    #[arg(long, value_name = "DIR", default_value = "out/paper")]
    out: PathBuf,
    /// Flights per case under the scenario's launch scatter ([dispersion]), beside the
    /// nominal flights; flight k of every case flies draw k. 0: the nominal flights alone.
    #[arg(long, value_name = "K", default_value = "16", value_parser = parse_ensemble, allow_hyphen_values = true)]
    ensemble: usize,
    /// Seed of the draws [default: 0] (refused with --ensemble 0, which draws nothing).
    #[arg(long, value_name = "S", value_parser = parse_seed, allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Flights per SIMD vector: auto, 1, 2, 4 or 8 (results do not depend on it) [default: auto]
    /// (refused with --ensemble 0).
    #[arg(long, value_name = "L", value_parser = Lanes::parse)]
    lanes: Option<Lanes>,
    /// Write no replay.html (the 3D replay page of the four cases).
    #[arg(long)]
    no_replay: bool,
    #[command(flatten)]
    overrides: Overrides,
}

#[derive(Args)]
struct RunArgs {
    /// Scenario file (TOML); keys left out take the reference defaults.
    scenario: Option<PathBuf>,
    /// Output folder [default: out/<scenario file name>, or out/reference].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Fly K draws of the scenario's launch scatter ([dispersion]) instead of the one
    /// nominal flight: ensemble.json, flights.csv and the ensemble figures. 0: the nominal flight.
    #[arg(long, value_name = "K", value_parser = parse_ensemble, allow_hyphen_values = true)]
    ensemble: Option<usize>,
    /// Seed of the draws [default: 0] (with --ensemble K > 0).
    #[arg(long, value_name = "S", requires = "ensemble", value_parser = parse_seed, allow_hyphen_values = true)]
    seed: Option<u64>,
    /// Flights per SIMD vector: auto, 1, 2, 4 or 8 (results do not depend on it) [default: auto]
    /// (with --ensemble K > 0).
    #[arg(long, value_name = "L", requires = "ensemble", value_parser = Lanes::parse)]
    lanes: Option<Lanes>,
    /// Write no replay.html (the 3D replay page of the flight; an ensemble writes none).
    #[arg(long)]
    no_replay: bool,
    #[command(flatten)]
    overrides: Overrides,
}

/// `--ensemble K`: a whole number of flights, 0 to [`ensemble::MAX_FLIGHTS`].
fn parse_ensemble(s: &str) -> Result<usize, String> {
    flights(s, "the nominal flight alone")
}

/// `bench --ensemble-flights K`: as `--ensemble`, 0 measuring no ensemble.
fn parse_bench_flights(s: &str) -> Result<usize, String> {
    flights(s, "no ensemble measured")
}

fn flights(s: &str, zero: &str) -> Result<usize, String> {
    match s.parse::<i64>() {
        Ok(k) if (0..=ensemble::MAX_FLIGHTS as i64).contains(&k) => Ok(k as usize),
        _ => Err(format!("`{s}`: allowed a whole number of flights from 0 to {} (0: {zero})", ensemble::MAX_FLIGHTS)),
    }
}

/// `--seed` or `--lanes` with `--ensemble 0`, which flies no draw: refused, as an
/// option that would be read and not used.
fn nothing_to_draw(flights: usize, seed: bool, lanes: bool) -> Result<(), Error> {
    let given = [(seed, "seed"), (lanes, "lanes")].into_iter().find(|(given, _)| *given);
    match given {
        Some((_, name)) if flights == 0 => Err(Error::Invalid {
            origin: format!("--{name}"),
            key: name.into(),
            message: format!(
                "--{name} with --ensemble 0: the nominal flights draw nothing, so it would not be used; leave it out or give --ensemble K > 0"
            ),
        }),
        _ => Ok(()),
    }
}

/// `--seed S`: a whole number from 0 to 2^64 - 1.
fn parse_seed(s: &str) -> Result<u64, String> {
    s.parse::<u64>().map_err(|_| format!("`{s}`: allowed a whole number from 0 to {}", u64::MAX))
}

#[derive(Args)]
struct CompareArgs {
    /// Scenario files (TOML), one case each, named after the file.
    #[arg(required = true, num_args = 1..)]
    scenarios: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "out/compare")]
    out: PathBuf,
    /// Write no replay.html (the 3D replay page of the cases).
    #[arg(long)]
    no_replay: bool,
    /// Overrides applied to every scenario.
    #[command(flatten)]
    overrides: Overrides,
}

#[derive(Args)]
struct ScenarioArgs {
    /// File to write (default: standard output).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
}

#[derive(Args)]
struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    #[command(flatten)]
    overrides: Overrides,
}

/// Progress bars, drawn only once a run has lasted a second, and only on a terminal.
struct Progress {
    multi: MultiProgress,
    start: Instant,
    enabled: bool,
    shown: Arc<AtomicBool>,
}

impl Progress {
    fn new(quiet: bool) -> Progress {
        Progress {
            multi: MultiProgress::with_draw_target(ProgressDrawTarget::hidden()),
            start: Instant::now(),
            enabled: !quiet && std::io::stderr().is_terminal(),
            shown: Arc::new(AtomicBool::new(false)),
        }
    }

    /// A bar for one case and the callback that moves it.
    fn bar(&self, name: &str) -> (ProgressBar, impl Fn(f64) + Sync) {
        let bar = self.multi.add(ProgressBar::new(1000));
        bar.set_style(
            ProgressStyle::with_template("{prefix:>12} [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})")
                .expect("the template is valid")
                .progress_chars("=> "),
        );
        bar.set_prefix(name.to_string());
        let (b, multi, shown, start, enabled) =
            (bar.clone(), self.multi.clone(), self.shown.clone(), self.start, self.enabled);
        let tick = move |fraction: f64| {
            b.set_position((fraction * 1000.0) as u64);
            if enabled && start.elapsed() > Duration::from_secs(1) && !shown.swap(true, Ordering::Relaxed) {
                multi.set_draw_target(ProgressDrawTarget::stderr());
            }
        };
        (bar, tick)
    }
}

mod bench;

#[global_allocator]
static ALLOCATOR: bench::PeakAlloc = bench::PeakAlloc;

fn main() {
    let cli = Cli::parse();
    netcast_io::interrupt::install();
    let destination = destination(&cli);
    if let Err(e) = run(cli) {
        if let Some(signal) = netcast_core::stop::requested() {
            // The staging folder is gone by now (dropped on the way out).
            let kept = match destination {
                Some(out) => format!("nothing written; {} is as it was before the command", out.display()),
                None => "nothing written".to_string(),
            };
            eprintln!("interrupted by {}: {kept}", netcast_core::stop::signal_name(signal));
            std::process::exit(netcast_io::interrupt::exit_code(signal));
        }
        let e = match &destination {
            Some(out) => netcast_io::outdir::in_place(e, out),
            None => e,
        };
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// The output folder of a command that writes through a staging folder.
fn destination(cli: &Cli) -> Option<PathBuf> {
    match &cli.command {
        Command::Paper(a) => Some(a.out.clone()),
        Command::Compare(a) => Some(a.out.clone()),
        Command::Run(a) => Some(a.out.clone().unwrap_or_else(|| {
            Path::new("out").join(a.scenario.as_deref().map_or_else(|| "reference".to_string(), stem))
        })),
        _ => None,
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    if let Some(n) = cli.threads {
        // Built once, before any parallel work: it fails only when the system
        // cannot start that many threads (a memory or process limit).
        rayon::ThreadPoolBuilder::new().num_threads(n as usize).build_global().map_err(|e| Error::Invalid {
            origin: format!("--threads {n}"),
            key: "threads".into(),
            message: format!("cannot start {n} worker threads: {e}; ask for fewer"),
        })?;
    }
    // Run the command on a worker of the pool: the force passes of a large net then
    // fork and join inside the pool instead of handing each pass to it from outside.
    rayon::scope(|_| run_command(cli))
}

fn run_command(cli: Cli) -> Result<(), Error> {
    let quiet = cli.quiet;
    let options = |s: &StudyOptions| netcast_study::Options {
        threads: cli.threads.map(usize::from),
        limit: s.limit,
        quiet,
        no_figures: s.no_figures,
        shard: None,
        lanes: s.lanes,
        stop: netcast_core::stop::Token::default(),
    };
    match cli.command {
        Command::Sweep(SweepArgs { merge: Some(SweepCommand::Merge { dirs, out, no_figures }), .. }) => {
            // A merge flies nothing: --threads (global) would be read and ignored.
            study(match cli.threads {
                Some(_) => Err(netcast_study::cli::merge_takes_no("--threads")),
                None => Ok(netcast_study::cli::Command::Merge {
                    dirs,
                    out,
                    options: netcast_study::Options { quiet, no_figures, ..Default::default() },
                }),
            })
        }
        Command::Sweep(a) => {
            let shard = a.shard.as_deref().map(|s| {
                s.parse::<netcast_study::ShardArg>().and_then(|s| s.resolve(&netcast_study::shard::process_environment))
            });
            study(shard.transpose().map(|shard| netcast_study::cli::Command::Sweep {
                plan: a.plan.expect("clap requires the plan"),
                out: a.out.expect("clap requires --out"),
                options: netcast_study::Options { shard, ..options(&a.study) },
            }))
        }
        Command::Optimize(a) => study(match a.shard {
            Some(_) => Err(netcast_study::shard::optimize_runs_on_one_node()),
            None => Ok(netcast_study::cli::Command::Optimize { plan: a.plan, out: a.out, options: options(&a.study) }),
        }),
        Command::Paper(a) => {
            nothing_to_draw(a.ensemble, a.seed.is_some(), a.lanes.is_some())?;
            let base = scenario_file::load(None, &a.overrides.set)?;
            base.check_paper_base().map_err(|e| Error::Invalid {
                origin: "netcast paper".into(),
                key: e.key().to_string(),
                message: e.to_string(),
            })?;
            let (seed, lanes) = (a.seed.unwrap_or(0), a.lanes.unwrap_or_default());
            let cases: Vec<(String, Scenario)> =
                base.paper_cases().into_iter().map(|(name, s)| (name.to_string(), s)).collect();
            let title = "netcast paper: the reference net without and with control";
            warn_if_huge(&cases.iter().map(|(_, s)| s.clone()).collect::<Vec<_>>(), a.ensemble);
            let (staging, results) = run_cases(&a.out, cases.clone(), !a.no_replay, quiet)?;
            let ensembles = if a.ensemble > 0 {
                let ensembles = fly_ensembles(&cases, a.ensemble, seed, lanes, quiet);
                netcast_io::interrupt::check()?;
                for e in &ensembles {
                    let dir = staging.path().join(&e.name);
                    ensemble::write_ensemble_json(&dir.join("ensemble.json"), e)?;
                    ensemble::write_flights_csv(&dir.join("flights.csv"), e)?;
                }
                let reference = ensembles.iter().find(|e| e.name == ensemble::REFERENCE_CASE).expect("a paper case");
                ensemble::write_comparison_json(&staging.path().join("ensemble.json"), &ensembles, reference)?;
                figures::ensemble(staging.path(), &ensembles)?;
                ensembles
            } else {
                Vec::new()
            };
            figures::all(staging.path(), &results)?;
            report::write(staging.path(), title, &results, true, &ensembles)?;
            if !a.no_replay {
                replay::write_cases(staging.path(), title, &results)?;
            }
            let dir = staging.commit()?;
            if !quiet {
                print!("{}", report::table(&results));
                if let Some(first) = ensembles.first() {
                    println!("\n{}\n", report::dispersion_line(first));
                    print!("{}", report::ensemble_table(&ensembles));
                    let reference =
                        ensembles.iter().find(|e| e.name == ensemble::REFERENCE_CASE).expect("a paper case");
                    println!();
                    print!("{}", report::answers(&ensembles, reference));
                } else {
                    println!("\nnominal flights only (--ensemble 0): no launch scatter");
                }
                println!("wrote {} (see report.md)", dir.display());
                if !a.no_replay {
                    print_replay(&dir);
                }
            }
            Ok(())
        }
        Command::Run(a) => {
            if let Some(k) = a.ensemble {
                nothing_to_draw(k, a.seed.is_some(), a.lanes.is_some())?;
            }
            let scenario = scenario_file::load(a.scenario.as_deref(), &a.overrides.set)?;
            let name = a.scenario.as_deref().map_or_else(|| "reference".to_string(), stem);
            let out = a.out.unwrap_or_else(|| Path::new("out").join(&name));
            warn_if_huge(std::slice::from_ref(&scenario), a.ensemble.unwrap_or(0));
            let staging = Staging::new(&out)?;
            if let Some(k) = a.ensemble.filter(|&k| k > 0) {
                if a.no_replay {
                    return Err(Error::Invalid {
                        origin: "--no-replay".into(),
                        key: "no-replay".into(),
                        message: format!(
                            "--no-replay with --ensemble {k}: an ensemble writes no replay.html (it is the page of one flight); leave --no-replay out"
                        ),
                    });
                }
                let seed = a.seed.unwrap_or(0);
                let cases = [(name.clone(), scenario)];
                ensemble::preflight(&cases)?;
                let e = fly_ensembles(&cases, k, seed, a.lanes.unwrap_or_default(), quiet).remove(0);
                netcast_io::interrupt::check()?;
                let dir = staging.path();
                ensemble::write_ensemble_json(&dir.join("ensemble.json"), &e)?;
                ensemble::write_flights_csv(&dir.join("flights.csv"), &e)?;
                let toml_path = dir.join("scenario.toml");
                std::fs::write(&toml_path, keys::commented_toml(&e.scenario))
                    .map_err(|err| Error::write(&toml_path, err))?;
                figures::ensemble(dir, std::slice::from_ref(&e))?;
                report::write_ensemble(dir, &format!("netcast run: {name}, an ensemble of {k} flights"), &e)?;
                let dir = staging.commit()?;
                if !quiet {
                    println!("{}\n", report::dispersion_line(&e));
                    print!("{}", report::ensemble_table(std::slice::from_ref(&e)));
                    println!("wrote {} (see report.md)", dir.display());
                }
                return Ok(());
            }
            let progress = Progress::new(quiet);
            let (bar, tick) = progress.bar(&name);
            let result = case::run_case(&name, &scenario, staging.path(), !a.no_replay, &tick)?;
            bar.finish_and_clear();
            let cases = [result];
            let title = format!("netcast run: {name}");
            report::write(staging.path(), &title, &cases, false, &[])?;
            if !a.no_replay {
                replay::write_cases(staging.path(), &title, &cases)?;
            }
            finish(staging, &cases, !a.no_replay, quiet)
        }
        Command::Compare(a) => {
            let mut cases: Vec<(String, Scenario)> = Vec::new();
            for path in &a.scenarios {
                let scenario = scenario_file::load(Some(path), &a.overrides.set)?;
                let base = stem(path);
                if let Some(why) = netcast_io::case::unfit_case_name(&base) {
                    return Err(Error::Invalid {
                        origin: path.display().to_string(),
                        key: "case".into(),
                        message: format!(
                            "the case name `{base}`, from the file's name, {why}: it names the case's folder under --out; rename the file"
                        ),
                    });
                }
                let mut name = base.clone();
                let mut k = 2;
                while cases.iter().any(|(n, _)| *n == name) {
                    name = format!("{base}-{k}");
                    k += 1;
                }
                cases.push((name, scenario));
            }
            let names: Vec<&str> = cases.iter().map(|(n, _)| n.as_str()).collect();
            let title = format!("netcast compare: {}", names.join(", "));
            let (staging, results) = run_cases(&a.out, cases, !a.no_replay, quiet)?;
            figures::all(staging.path(), &results)?;
            report::write(staging.path(), &title, &results, true, &[])?;
            if !a.no_replay {
                replay::write_cases(staging.path(), &title, &results)?;
            }
            finish(staging, &results, !a.no_replay, quiet)
        }
        Command::Scenario(a) => {
            // It writes a file and flies nothing: --threads (global) would be read and ignored.
            if let Some(n) = cli.threads {
                return Err(Error::Invalid {
                    origin: format!("--threads {n}"),
                    key: "threads".into(),
                    message:
                        "scenario takes no --threads: it writes the default scenario and flies nothing; leave it out"
                            .into(),
                });
            }
            let text = keys::commented_toml(&Scenario::default());
            match a.out {
                Some(path) => {
                    if path.is_dir() {
                        return Err(Error::write(&path, "the output path is a folder, not a file"));
                    }
                    netcast_io::outdir::write_file(&path, text.as_bytes())?;
                    if !quiet {
                        println!("wrote {}", path.display());
                    }
                }
                None => print!("{text}"),
            }
            Ok(())
        }
        Command::Bench(a) => {
            // An option with nothing to act on is refused, not read and dropped.
            let unused = [
                (
                    a.ensemble_duration.is_some() && a.ensemble_flights == 0,
                    "--ensemble-duration",
                    "--ensemble-flights 0",
                ),
                (
                    a.lanes.is_some() && a.ensemble_flights == 0 && a.no_paper,
                    "--lanes",
                    "--ensemble-flights 0 and --no-paper",
                ),
            ];
            if let Some(&(_, option, with)) = unused.iter().find(|(unused, ..)| *unused) {
                return Err(Error::Invalid {
                    origin: option.into(),
                    key: option.trim_start_matches('-').into(),
                    message: format!("{option} with {with}: nothing it sets is measured; leave it out"),
                });
            }
            let sizes: Vec<usize> = a.sizes.iter().map(|&n| n as usize).collect();
            let options = bench::Options {
                sizes,
                span: match a.steps {
                    Some(k) => bench::Span::Steps(k),
                    None => bench::Span::Wall(a.seconds),
                },
                paper: !a.no_paper,
                rounds: a.rounds as usize,
                against_one_thread: a.against_one_thread,
                lanes: a.lanes.unwrap_or_default(),
                ensemble_flights: a.ensemble_flights,
                ensemble_duration: a.ensemble_duration.unwrap_or(1.0),
            };
            let result = bench::run(&options).map_err(|e| Error::Simulation { case: "bench".into(), source: e })?;
            if a.json {
                println!("{}", serde_json::to_string_pretty(&result).expect("the result serialises"));
            } else if !quiet {
                print!("{}", bench::table(&result));
            }
            Ok(())
        }
        Command::Check(a) => {
            let s = scenario_file::load(Some(&a.scenario), &a.overrides.set)?;
            // The flight built as `run` builds it (no step taken), so that `check`
            // refuses all that `run` would before its first step: the model, the
            // contact's interval against the step, a target over the folded net.
            let sim = netcast_core::Simulation::new(&s).map_err(|e| match e {
                netcast_core::SimError::Scenario(e) => Error::Invalid {
                    origin: a.scenario.display().to_string(),
                    key: e.key().to_string(),
                    message: e.to_string(),
                },
                other => Error::Simulation { case: a.scenario.display().to_string(), source: other },
            })?;
            let estimate = Estimate::of(&s, sim.model(), rayon::current_num_threads());
            drop(sim);
            if let Some(w) = estimate.warning() {
                eprintln!("{w}");
            }
            if !quiet {
                println!(
                    "{}: valid ({} x {} net, {} s, belts {}, brake {} N)",
                    a.scenario.display(),
                    s.net.nodes_per_edge,
                    s.net.nodes_per_edge,
                    s.duration,
                    if s.belts.enabled { "on" } else { "off" },
                    s.brake.force
                );
                println!("estimate: {}", estimate.describe());
            }
            Ok(())
        }
    }
}

/// Prints a warning, before they start, when flights run side by side, and then
/// `draws` draws of each of them, are estimated over 4 GB or 30 minutes on this
/// machine ([`Estimate`]).
fn warn_if_huge(scenarios: &[Scenario], draws: usize) {
    let threads = rayon::current_num_threads();
    let built: Vec<(&Scenario, netcast_core::Model)> =
        scenarios.iter().filter_map(|s| netcast_core::Model::build(s).ok().map(|m| (s, m))).collect();
    let flights: Vec<Estimate> = built.iter().map(|(s, m)| Estimate::of(s, m, threads)).collect();
    let mut estimate = if flights.len() == 1 { flights[0] } else { Estimate::side_by_side(&flights, threads) };
    if draws > 0 {
        for (s, m) in &built {
            let one = Estimate::of(s, m, 1);
            estimate = estimate.then(&Estimate::ensemble(&one, draws, !s.has_capture(), threads));
        }
    }
    if let Some(w) = estimate.warning() {
        eprintln!("{w}");
    }
}

/// Flies `k` draws of each case through the batch engine, with one progress bar.
fn fly_ensembles(cases: &[(String, Scenario)], k: usize, seed: u64, lanes: Lanes, quiet: bool) -> Vec<Ensemble> {
    let progress = Progress::new(quiet);
    let total = (cases.len() * k) as f64;
    let (bar, tick) = progress.bar("ensemble");
    let done = AtomicUsize::new(0);
    let on_done = || tick((done.fetch_add(1, Ordering::Relaxed) + 1) as f64 / total);
    let ensembles = ensemble::fly(cases, k, seed, lanes, &on_done, &netcast_core::stop::Token::default());
    bar.finish_and_clear();
    ensembles
}

/// Runs several cases in parallel, each into its own sub-folder of a new staging
/// folder for `out` (keeping their replay frames with `replay`); the caller writes
/// the figures, the report and the replay page at the top.
fn run_cases(
    out: &Path,
    cases: Vec<(String, Scenario)>,
    replay: bool,
    quiet: bool,
) -> Result<(Staging, Vec<CaseResult>), Error> {
    let staging = Staging::new(out)?;
    let progress = Progress::new(quiet);
    let bars: Vec<_> = cases.iter().map(|(name, _)| progress.bar(name)).collect();
    let results: Vec<CaseResult> = cases
        .par_iter()
        .zip(bars.par_iter())
        .map(|((name, scenario), (bar, tick))| {
            let r = case::run_case(name, scenario, &staging.path().join(name), replay, tick);
            bar.finish_and_clear();
            r
        })
        .collect::<Result<_, _>>()?;
    Ok((staging, results))
}

fn finish(staging: Staging, cases: &[CaseResult], replay: bool, quiet: bool) -> Result<(), Error> {
    let dir = staging.commit()?;
    if !quiet {
        print!("{}", report::table(cases));
        println!("wrote {} (see report.md)", dir.display());
        if replay {
            print_replay(&dir);
        }
    }
    Ok(())
}

/// Prints where the replay page of `dir` is, as a `file://` address a browser opens.
fn print_replay(dir: &Path) {
    let page = dir.join(replay::FILE);
    let absolute = std::fs::canonicalize(&page).unwrap_or(page);
    println!("3D replay: {}", file_url(&absolute));
}

/// The `file://` address of an absolute path: bytes other than letters, digits,
/// `/` and `-._~` percent-encoded (RFC 3986).
fn file_url(path: &Path) -> String {
    let mut url = String::from("file://");
    for &b in path.to_string_lossy().as_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            url.push(b as char);
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    url
}

/// Runs a design-study command (netcast-study); its errors end the program here.
fn study(cmd: netcast_study::Result<netcast_study::cli::Command>) -> Result<(), Error> {
    match cmd.and_then(|c| netcast_study::cli::execute(&c)) {
        Ok(0) => Ok(()),
        Ok(code) => std::process::exit(code),
        Err(netcast_study::Error::Interrupted { signal, message }) => {
            eprintln!("interrupted by {}: {message}", netcast_core::stop::signal_name(signal));
            std::process::exit(netcast_io::interrupt::exit_code(signal))
        }
        Err(e @ netcast_study::Error::Usage(_)) => {
            eprintln!("error: {e}");
            std::process::exit(2)
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1)
        }
    }
}

/// A case name from a file name.
fn stem(path: &Path) -> String {
    path.file_stem().map_or_else(|| "scenario".to_string(), |s| s.to_string_lossy().into_owned())
}
