//! The study commands as plain arguments, for the `netcast-study` program and for
//! any front end that wants them whole:
//!
//! ```text
//! sweep PLAN.toml --out DIR [--shard K/N|auto|auto/N] [--threads N] [--limit N] [--quiet] [--no-figures]
//! sweep merge DIR... --out DIR
//! optimize PLAN.toml --out DIR [--threads N] [--limit N] [--quiet] [--no-figures]
//! ```

use crate::error::{Error, Result};
use crate::shard::{process_environment, ShardArg};
use crate::{merge, run_optimize, run_sweep, LoadedPlan, Options};
use std::path::PathBuf;

/// The usage text.
pub const USAGE: &str = "usage:
  netcast-study sweep PLAN.toml --out DIR [--shard K/N|auto|auto/N] [--threads N] [--limit N] [--quiet] [--no-figures]
  netcast-study sweep merge DIR... --out DIR
  netcast-study optimize PLAN.toml --out DIR [--threads N] [--limit N] [--quiet] [--no-figures]";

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

fn usage(msg: &str) -> Error {
    Error::Mismatch(format!("{msg}\n{USAGE}"))
}

/// Parses the arguments after the program name.
pub fn parse(args: &[String]) -> Result<Command> {
    let mut it = args.iter();
    let verb = it.next().ok_or_else(|| usage("no command"))?;
    let mut rest: Vec<&String> = it.collect();
    let is_merge = verb == "sweep" && rest.first().is_some_and(|a| *a == "merge");
    if is_merge {
        rest.remove(0);
    }
    let mut options = Options::default();
    let mut out = None;
    let mut shard = None;
    let mut free = Vec::new();
    let mut i = 0;
    while i < rest.len() {
        let a = rest[i].as_str();
        let mut value = || -> Result<String> {
            i += 1;
            rest.get(i).map(|s| s.to_string()).ok_or_else(|| usage(&format!("{a} needs a value")))
        };
        match a {
            "--out" | "-o" => out = Some(PathBuf::from(value()?)),
            "--shard" => shard = Some(value()?.parse::<ShardArg>()?),
            "--threads" | "-j" => {
                let v = value()?;
                options.threads = Some(v.parse().map_err(|_| usage(&format!("--threads `{v}`: not a count")))?)
            }
            "--limit" => {
                let v = value()?;
                options.limit = Some(v.parse().map_err(|_| usage(&format!("--limit `{v}`: not a count")))?)
            }
            "--quiet" | "-q" => options.quiet = true,
            "--no-figures" => options.no_figures = true,
            s if s.starts_with('-') => return Err(usage(&format!("unknown option `{s}`"))),
            s => free.push(PathBuf::from(s)),
        }
        i += 1;
    }
    let out = out.ok_or_else(|| usage("give the output folder with --out DIR"))?;
    if shard.is_some() {
        if is_merge {
            return Err(usage("sweep merge takes no --shard: it joins the folders of every slice"));
        }
        if verb == "optimize" {
            return Err(crate::shard::optimize_runs_on_one_node());
        }
    }
    if verb == "sweep" {
        options.shard = shard.map(|s: ShardArg| s.resolve(&process_environment)).transpose()?;
    }
    match (verb.as_str(), is_merge) {
        ("sweep", true) => {
            if free.is_empty() {
                return Err(usage("sweep merge: give the shard folders to join"));
            }
            Ok(Command::Merge { dirs: free, out, options })
        }
        ("sweep", false) | ("optimize", _) => {
            if free.len() != 1 {
                return Err(usage(&format!("{verb}: give exactly one plan file")));
            }
            let plan = free.remove(0);
            Ok(if verb == "sweep" {
                Command::Sweep { plan, out, options }
            } else {
                Command::Optimize { plan, out, options }
            })
        }
        (v, _) => Err(usage(&format!("unknown command `{v}`"))),
    }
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
                    "sweep {}: {} of {} runs done ({} reused, {} run now): {} ok, {} invalid, {} failed; {}",
                    if o.complete { "complete" } else { "stopped" },
                    o.ok + o.invalid + o.failed,
                    o.selected,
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
                    "merged {} folders: {} runs: {} ok, {} invalid, {} failed; {}",
                    dirs.len(),
                    o.total_runs,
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
                    format!("optimize stopped after {} new runs ({} reused); run it again to go on", o.ran, o.reused),
                );
                return Ok(3);
            }
            say(
                options,
                format!(
                    "optimize complete: {} runs ({} reused, {} run now); Pareto set of {} in {}",
                    o.evaluations,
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
