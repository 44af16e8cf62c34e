//! The study commands as plain arguments, for the `netcast-study` program and for
//! any front end that wants them whole. They are the arguments of `netcast sweep`,
//! `netcast sweep merge` and `netcast optimize`, spelled the same way:
//!
//! ```text
//! [-q] [--threads N] sweep PLAN.toml --out DIR [--shard K/N|auto|auto/N] [--limit N] [--no-figures] [--lanes L]
//! [-q] sweep merge DIR... --out DIR [--no-figures]
//! [-q] [--threads N] optimize PLAN.toml --out DIR [--limit N] [--no-figures] [--lanes L]
//! ```
//!
//! `-q`/`--quiet` and `--threads` go before or after the command; `--opt VALUE` or
//! `--opt=VALUE`; an option given twice, `--threads` outside 1..=1024 ([`MAX_THREADS`]) and an option
//! that a command does not take are refused (exit code 2), as `netcast` refuses them;
//! `--help` (or `-h`) prints the usage.

use crate::error::{Error, Result};
use crate::shard::{process_environment, ShardArg};
use crate::{merge, run_optimize, run_sweep, LoadedPlan, Options};
use netcast_core::batch::Lanes;
use std::path::PathBuf;

/// The usage text.
pub const USAGE: &str = "usage:
  netcast-study [-q] [--threads N] sweep PLAN.toml --out DIR [--shard K/N|auto|auto/N] [--limit N] [--no-figures] [--lanes L]
  netcast-study [-q] sweep merge DIR... --out DIR [--no-figures]
  netcast-study [-q] [--threads N] optimize PLAN.toml --out DIR [--limit N] [--no-figures] [--lanes L]
options (the same as netcast's; -q and --threads go before or after the command):
  -q, --quiet        print nothing but errors
  --threads N        runs in parallel, 1 to 1024 (default: every core); results do not depend on it
  --out DIR          output folder; the same command again resumes it
  --shard K/N        sweep only slice K of N; auto or auto/N: from a SLURM or Kubernetes job array
  --limit N          run at most N new runs, then stop (exit code 3; the same command goes on)
  --no-figures       write no figures
  --lanes L          flights per SIMD batch: auto, 1, 2, 4 or 8 (default auto); results do not depend on it
  -h, --help         print this help";

/// A parsed command.
#[derive(Clone, Debug)]
pub enum Command {
    /// Run a sweep (or one slice of it).
    Sweep {
        /// The plan file.
        plan: PathBuf,
        /// The output folder.
        out: PathBuf,
        /// Options.
        options: Options,
    },
    /// Join the slices of a sweep.
    Merge {
        /// The slice folders.
        dirs: Vec<PathBuf>,
        /// The output folder.
        out: PathBuf,
        /// Options.
        options: Options,
    },
    /// Run an optimisation.
    Optimize {
        /// The plan file.
        plan: PathBuf,
        /// The output folder.
        out: PathBuf,
        /// Options.
        options: Options,
    },
}

/// What the arguments ask for.
#[derive(Clone, Debug)]
pub enum Parsed {
    /// `--help`: print [`USAGE`].
    Help,
    /// `--version`.
    Version,
    /// A command to run.
    Run(Command),
}

fn usage(msg: &str) -> Error {
    Error::Usage(format!("{msg}\n{USAGE}"))
}

/// Why `sweep merge` refuses an option: it flies no run.
pub fn merge_takes_no(option: &str) -> Error {
    Error::Usage(format!(
        "sweep merge takes no {option}: it joins the stored runs of the slices and flies none (it takes only the \
         folders, --out, --no-figures and -q)"
    ))
}

/// The most worker threads, as `netcast --threads`, `netcast-study --threads` and
/// the Python module's `threads` take them. Idle rayon workers look for work in
/// every other worker's queue before they sleep, so starting N threads costs about
/// N squared: on 2 cores, 1024 threads added 14 s to a 0.2 s flight, 4096 more than
/// a minute, and 65535 had started 2418 threads after 80 s with the machine
/// starved (and would fail past the kernel's 65530 memory maps, two a thread).
/// 1024 is above the hardware threads of the nodes a study runs on (a two-socket
/// node has a few hundred); the results do not depend on the count.
pub const MAX_THREADS: usize = 1024;

/// Why `--threads N` is refused, as `netcast` and `netcast-study` say it.
pub fn threads_out_of_range(value: &str) -> String {
    format!("invalid value '{value}' for '--threads <N>': {value} is not in 1..={MAX_THREADS}")
}

/// Parses the arguments after the program name into a command.
pub fn parse(args: &[String]) -> Result<Command> {
    match parse_args(args)? {
        Parsed::Run(c) => Ok(c),
        Parsed::Help | Parsed::Version => Err(usage("no command")),
    }
}

/// Parses the arguments after the program name: a command, or `--help` / `--version`.
pub fn parse_args(args: &[String]) -> Result<Parsed> {
    let mut verb: Option<&str> = None;
    let mut is_merge = false;
    let mut options = Options::default();
    let mut given: Vec<&'static str> = Vec::new();
    let mut out = None;
    let mut shard = None;
    let mut free = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let raw = args[i].as_str();
        // `--opt=value` is `--opt value`.
        let (a, inline) = match raw.split_once('=') {
            Some((o, v)) if o.starts_with("--") => (o, Some(v.to_string())),
            _ => (raw, None),
        };
        let name: Option<&'static str> = match a {
            "--out" | "-o" => Some("--out"),
            "--shard" => Some("--shard"),
            "--threads" | "-j" => Some("--threads"),
            "--limit" => Some("--limit"),
            "--lanes" => Some("--lanes"),
            "--quiet" | "-q" => Some("--quiet"),
            "--no-figures" => Some("--no-figures"),
            _ => None,
        };
        if let Some(n) = name {
            if given.contains(&n) {
                return Err(usage(&format!("the argument '{n}' cannot be used multiple times")));
            }
            given.push(n);
        }
        let takes_value = matches!(name, Some("--out" | "--shard" | "--threads" | "--limit" | "--lanes"));
        if !takes_value && inline.is_some() {
            return Err(usage(&format!("{a} takes no value")));
        }
        let value = if takes_value {
            match inline {
                Some(v) => v,
                None => {
                    i += 1;
                    args.get(i).cloned().ok_or_else(|| usage(&format!("{a} needs a value")))?
                }
            }
        } else {
            String::new()
        };
        match a {
            "--help" | "-h" => return Ok(Parsed::Help),
            "--version" | "-V" => return Ok(Parsed::Version),
            _ if name == Some("--out") => out = Some(PathBuf::from(value)),
            _ if name == Some("--shard") => shard = Some(value.parse::<ShardArg>()?),
            _ if name == Some("--threads") => {
                options.threads = Some(match value.parse::<usize>() {
                    Ok(n) if (1..=MAX_THREADS).contains(&n) => n,
                    Ok(n) => return Err(usage(&threads_out_of_range(&n.to_string()))),
                    Err(_) => return Err(usage(&format!("invalid value '{value}' for '--threads <N>': not a count"))),
                })
            }
            _ if name == Some("--limit") => {
                options.limit = Some(
                    value
                        .parse()
                        .map_err(|_| usage(&format!("invalid value '{value}' for '--limit <N>': not a count")))?,
                )
            }
            _ if name == Some("--lanes") => {
                options.lanes = Lanes::parse(&value)
                    .map_err(|e| usage(&format!("invalid value '{value}' for '--lanes <L>': {e}")))?
            }
            _ if name == Some("--quiet") => options.quiet = true,
            _ if name == Some("--no-figures") => options.no_figures = true,
            s if s.starts_with('-') && s.len() > 1 => return Err(usage(&format!("unknown option `{s}`"))),
            s if verb.is_none() => verb = Some(s),
            "merge" if verb == Some("sweep") && !is_merge && free.is_empty() => is_merge = true,
            s => free.push(PathBuf::from(s)),
        }
        i += 1;
    }
    let verb = verb.ok_or_else(|| usage("no command"))?;
    if !matches!(verb, "sweep" | "optimize") {
        return Err(usage(&format!("unknown command `{verb}`")));
    }
    if is_merge {
        for o in ["--shard", "--threads", "--limit", "--lanes"] {
            if given.contains(&o) {
                return Err(merge_takes_no(o));
            }
        }
    }
    let out = out.ok_or_else(|| usage("give the output folder with --out DIR"))?;
    if shard.is_some() && verb == "optimize" {
        return Err(crate::shard::optimize_runs_on_one_node());
    }
    if verb == "sweep" {
        options.shard = shard.map(|s: ShardArg| s.resolve(&process_environment)).transpose()?;
    }
    Ok(Parsed::Run(if is_merge {
        if free.is_empty() {
            return Err(usage("sweep merge: give the shard folders to join"));
        }
        Command::Merge { dirs: free, out, options }
    } else {
        if free.len() != 1 {
            return Err(usage(&format!("{verb}: give exactly one plan file")));
        }
        let plan = free.remove(0);
        if verb == "sweep" {
            Command::Sweep { plan, out, options }
        } else {
            Command::Optimize { plan, out, options }
        }
    }))
}

/// A closing line on stderr, unless quiet.
fn say(options: &Options, line: String) {
    if !options.quiet {
        eprintln!("{line}");
    }
}

/// Runs a command; returns the process exit code (0: done; 3: stopped by --limit
/// before the end, resumable).
pub fn execute(cmd: &Command) -> Result<i32> {
    match cmd {
        Command::Sweep { plan, out, options } => {
            let plan = LoadedPlan::read(plan)?;
            let o = run_sweep(&plan, out, options)?;
            say(
                options,
                format!(
                    "sweep {}: {} of {} done ({} reused, {} run now): {} ok, {} invalid, {} failed; {}",
                    if o.complete { "complete" } else { "stopped" },
                    o.ok + o.invalid + o.failed,
                    crate::count(o.selected, "run"),
                    o.reused,
                    o.ran,
                    o.ok,
                    o.invalid,
                    o.failed,
                    out.join("results.csv").display()
                ),
            );
            Ok(if o.complete { 0 } else { 3 })
        }
        Command::Merge { dirs, out, options } => {
            let o = merge(dirs, out, options)?;
            say(
                options,
                format!(
                    "merged {}: {}: {} ok, {} invalid, {} failed; {}",
                    crate::count(dirs.len(), "folder"),
                    crate::count(o.total_runs, "run"),
                    o.ok,
                    o.invalid,
                    o.failed,
                    out.join("results.csv").display()
                ),
            );
            Ok(0)
        }
        Command::Optimize { plan, out, options } => {
            let plan = LoadedPlan::read(plan)?;
            let o = run_optimize(&plan, out, options)?;
            if !o.complete {
                say(
                    options,
                    format!(
                        "optimize stopped after {} ({} reused); run it again to go on",
                        crate::count(o.ran, "new run"),
                        o.reused
                    ),
                );
                return Ok(3);
            }
            say(
                options,
                format!(
                    "optimize complete: {} ({} reused, {} run now); Pareto set of {} in {}",
                    crate::count(o.evaluations, "run"),
                    o.reused,
                    o.ran,
                    o.pareto.len(),
                    out.join("pareto.csv").display()
                ),
            );
            for (m, run, v, path) in &o.best {
                say(options, format!("  best {m} = {v} (run {run}): {}", path.display()));
            }
            Ok(0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn merge_refuses_a_shard_instead_of_ignoring_it() {
        let e = parse(&args("sweep merge a b --out m --shard 1/2")).unwrap_err().to_string();
        assert!(e.contains("sweep merge takes no --shard"), "{e}");
        for o in ["--limit 2", "--threads 2", "--lanes 4"] {
            let e = parse(&args(&format!("sweep merge a b --out m {o}"))).unwrap_err();
            assert!(matches!(e, Error::Usage(_)) && e.to_string().contains("sweep merge takes no --"), "{o}: {e}");
        }
        assert!(parse(&args("sweep merge a b --out m")).is_ok());
    }

    #[test]
    fn optimize_refuses_any_shard_saying_it_runs_on_one_node() {
        for s in ["1/2", "auto", "auto/4"] {
            let e = parse(&args(&format!("optimize p.toml --out o --shard {s}"))).unwrap_err();
            assert!(matches!(e, Error::OneNode(_)), "{s}: {e}");
        }
    }

    #[test]
    fn a_fixed_shard_is_kept() {
        let Command::Sweep { options, .. } = parse(&args("sweep p.toml --out o --shard 2/5")).unwrap() else {
            panic!("a sweep")
        };
        assert_eq!(options.shard, Some(crate::Shard { number: 2, count: 5 }));
    }
}
