//! The `--shard` argument: a slice given as `K/N`, or read from the job array that
//! runs the command (`auto`, `auto/N`).
//!
//! - **SLURM** (`sbatch --array=1-N`): the array task id is the slice number K, so
//!   the array runs 1 to N, like `--shard K/N`. `auto` takes N from
//!   `SLURM_ARRAY_TASK_COUNT`, or from `SLURM_ARRAY_TASK_MAX - SLURM_ARRAY_TASK_MIN + 1`
//!   where the count is not exported (older SLURM), and checks that the array is the
//!   whole of 1-N. A task resubmitted alone (`sbatch --array=3`) sees an array of one
//!   task and must be given the count: `auto/N`.
//! - **Kubernetes** (an Indexed Job): `JOB_COMPLETION_INDEX` is 0-based, so
//!   K = index + 1. The Job's `completions` are not in the pod's environment: give
//!   them, `auto/N`.
//!
//! The environment comes in as a function, so that the parsing is tested on plain
//! data; the programs pass `std::env::var`.

use crate::error::{Error, Result};
use crate::runner::Shard;

/// The SLURM array task id: the slice number K.
pub const SLURM_TASK_ID: &str = "SLURM_ARRAY_TASK_ID";
/// The tasks in the SLURM array: N.
pub const SLURM_TASK_COUNT: &str = "SLURM_ARRAY_TASK_COUNT";
/// The lowest task id of the SLURM array.
pub const SLURM_TASK_MIN: &str = "SLURM_ARRAY_TASK_MIN";
/// The highest task id of the SLURM array.
pub const SLURM_TASK_MAX: &str = "SLURM_ARRAY_TASK_MAX";
/// The 0-based index of a pod of a Kubernetes Indexed Job.
pub const KUBERNETES_INDEX: &str = "JOB_COMPLETION_INDEX";

/// A `--shard` argument as given.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShardArg {
    /// `K/N`.
    Fixed(Shard),
    /// `auto` (count: None) or `auto/N`: from the job array's environment.
    Auto {
        /// The slices in all, when given.
        count: Option<usize>,
    },
}

impl std::str::FromStr for ShardArg {
    type Err = Error;
    /// `K/N` (1 <= K <= N), `auto` or `auto/N` (N >= 1).
    fn from_str(s: &str) -> Result<ShardArg> {
        let t = s.trim();
        if t == "auto" {
            return Ok(ShardArg::Auto { count: None });
        }
        if let Some(n) = t.strip_prefix("auto/") {
            return match n.trim().parse::<usize>() {
                Ok(count) if count >= 1 => Ok(ShardArg::Auto { count: Some(count) }),
                _ => Err(Error::Shard(s.to_string())),
            };
        }
        s.parse::<Shard>().map(ShardArg::Fixed)
    }
}

impl ShardArg {
    /// The slice: as given, or from the job array of `env` (a variable's value by
    /// its name; the programs pass `|k| std::env::var(k).ok()`).
    pub fn resolve(&self, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
        match *self {
            ShardArg::Fixed(s) => Ok(s),
            ShardArg::Auto { count } => from_environment(count, env),
        }
    }
}

/// Why `optimize` takes no `--shard`: it runs on one node.
pub fn optimize_runs_on_one_node() -> Error {
    Error::OneNode(
        "optimize takes no --shard: it runs on one node. Each generation of NSGA-II is bred from the results of \
         the one before, so the tasks of a job array would have to wait for each other at every generation; run it \
         as one job with every core of a node (--threads), and it resumes the same way (docs/cluster.md)"
            .into(),
    )
}

/// The process's own environment, for [`ShardArg::resolve`].
pub fn process_environment(name: &str) -> Option<String> {
    std::env::var(name).ok()
}

fn refuse(message: String) -> Error {
    Error::ShardAuto(message)
}

/// A variable as a whole number, if set (an empty index counts as unset: no array).
fn whole(env: &dyn Fn(&str) -> Option<String>, name: &str) -> Result<Option<usize>> {
    match env(name) {
        None => Ok(None),
        Some(v) if v.trim().is_empty() => Ok(None),
        Some(v) => size(name, &v).map(Some),
    }
}

/// A variable of an array's size (count, bounds) as a whole number, if set: set but
/// empty is not a whole number, and is refused like any other.
fn whole_size(env: &dyn Fn(&str) -> Option<String>, name: &str) -> Result<Option<usize>> {
    env(name).map(|v| size(name, &v)).transpose()
}

fn size(name: &str, v: &str) -> Result<usize> {
    v.trim().parse::<usize>().map_err(|_| refuse(format!("{name}=`{v}` is not a whole number >= 0")))
}

/// The slice of this job-array task: see the module documentation. `count` is the
/// `N` of `auto/N`.
pub fn from_environment(count: Option<usize>, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard> {
    let slurm = whole(env, SLURM_TASK_ID)?;
    let kube = whole(env, KUBERNETES_INDEX)?;
    let given = count.map_or("auto".to_string(), |n| format!("auto/{n}"));
    match (slurm, kube) {
        (Some(id), Some(index)) => Err(refuse(format!(
            "--shard {given}: both {SLURM_TASK_ID}={id} (SLURM) and {KUBERNETES_INDEX}={index} (Kubernetes) are set; \
             give the slice as --shard K/N"
        ))),
        (Some(id), None) => slurm_shard(id, count, env, &given),
        (None, Some(index)) => {
            let Some(n) = count else {
                return Err(refuse(format!(
                    "--shard auto: {KUBERNETES_INDEX}={index} is set (a Kubernetes Indexed Job), but the Job's \
                     completions are not in the environment: give them, --shard auto/N"
                )));
            };
            if index >= n {
                return Err(refuse(format!(
                    "--shard {given}: {KUBERNETES_INDEX}={index} is not below the {n} completions (it is 0-based)"
                )));
            }
            Ok(Shard { number: index + 1, count: n })
        }
        (None, None) => {
            let job = env("SLURM_JOB_ID").filter(|v| !v.trim().is_empty()).map_or(String::new(), |j| {
                format!(" (SLURM_JOB_ID={j} is set: this SLURM job is not an array; submit it with sbatch --array=1-N)")
            });
            Err(refuse(format!(
                "--shard {given}: no job-array index in the environment: neither {SLURM_TASK_ID} (a SLURM job array) \
                 nor {KUBERNETES_INDEX} (a Kubernetes Indexed Job) is set{job}; outside an array give the slice as \
                 --shard K/N"
            )))
        }
    }
}

fn slurm_shard(id: usize, count: Option<usize>, env: &dyn Fn(&str) -> Option<String>, given: &str) -> Result<Shard> {
    if id == 0 {
        return Err(refuse(format!(
            "--shard {given}: {SLURM_TASK_ID}=0, but the array task id is the slice number K, 1 to N: \
             submit the array as --array=1-N"
        )));
    }
    let tasks = whole_size(env, SLURM_TASK_COUNT)?;
    let span = match (whole_size(env, SLURM_TASK_MIN)?, whole_size(env, SLURM_TASK_MAX)?) {
        (Some(lo), Some(hi)) if lo <= id && id <= hi => Some((lo, hi)),
        (Some(lo), Some(hi)) => {
            return Err(refuse(format!(
                "--shard {given}: {SLURM_TASK_ID}={id} lies outside {SLURM_TASK_MIN}={lo} .. {SLURM_TASK_MAX}={hi}"
            )))
        }
        _ => None,
    };
    match count {
        Some(n) => {
            let top = span.map_or(id, |(_, hi)| hi);
            if top > n {
                return Err(refuse(format!(
                    "--shard {given}: the array's task ids run to {top}, beyond the {} (task id = slice \
                     number, 1 to {n})",
                    crate::count(n, "slice")
                )));
            }
            Ok(Shard { number: id, count: n })
        }
        None => {
            if let (Some(c), Some((lo, hi))) = (tasks, span) {
                if c != hi - lo + 1 {
                    return Err(refuse(format!(
                        "--shard auto: the array's tasks {lo}-{hi} are not all there ({SLURM_TASK_COUNT}={c}): a \
                         stepped or sparse array does not tell the count of slices; submit --array=1-N, or give \
                         the count, --shard auto/N"
                    )));
                }
            }
            let Some((n, lo, hi)) = tasks.or(span.map(|(lo, hi)| hi - lo + 1)).map(|n| {
                let (lo, hi) = span.unwrap_or((1, n));
                (n, lo, hi)
            }) else {
                return Err(refuse(format!(
                    "--shard auto: {SLURM_TASK_ID}={id} is set, but neither {SLURM_TASK_COUNT} nor \
                     {SLURM_TASK_MIN}/{SLURM_TASK_MAX} is: give the count of slices, --shard auto/N"
                )));
            };
            if lo != 1 || hi != n || id > n {
                return Err(refuse(format!(
                    "--shard auto: this array runs tasks {lo}-{hi} ({n} in all), not the whole of 1-N, so its size \
                     is not the count of slices (a task resubmitted alone, sbatch --array=K, is an array of one): \
                     give the count, --shard auto/N"
                )));
            }
            Ok(Shard { number: id, count: n })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    /// The slice read from an environment given as pairs.
    fn shard(arg: &str, vars: &[(&str, &str)]) -> Result<Shard> {
        let env: HashMap<String, String> = vars.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        arg.parse::<ShardArg>()?.resolve(&|k: &str| env.get(k).cloned())
    }

    fn slice(number: usize, count: usize) -> Shard {
        Shard { number, count }
    }

    fn message(r: Result<Shard>) -> String {
        r.expect_err("refused").to_string()
    }

    #[test]
    fn fixed_slices_ignore_the_environment() {
        assert_eq!(shard("3/8", &[(SLURM_TASK_ID, "5"), (SLURM_TASK_COUNT, "6")]).unwrap(), slice(3, 8));
        assert!(matches!(shard("0/8", &[]), Err(Error::Shard(_))));
        assert!(matches!(shard("auto/0", &[]), Err(Error::Shard(_))));
        assert!(matches!(shard("auto/x", &[]), Err(Error::Shard(_))));
        assert!(matches!(shard("automatic", &[]), Err(Error::Shard(_))));
    }

    #[test]
    fn slurm_array_task_id_and_count_give_the_slice() {
        let env = [(SLURM_TASK_ID, "3"), (SLURM_TASK_COUNT, "4"), (SLURM_TASK_MIN, "1"), (SLURM_TASK_MAX, "4")];
        assert_eq!(shard("auto", &env).unwrap(), slice(3, 4));
        assert_eq!(shard("auto/4", &env).unwrap(), slice(3, 4));
        // The count alone, and the bounds alone (SLURM before the count was exported).
        assert_eq!(shard("auto", &[(SLURM_TASK_ID, "1"), (SLURM_TASK_COUNT, "16")]).unwrap(), slice(1, 16));
        assert_eq!(
            shard("auto", &[(SLURM_TASK_ID, "16"), (SLURM_TASK_MIN, "1"), (SLURM_TASK_MAX, "16")]).unwrap(),
            slice(16, 16)
        );
    }

    #[test]
    fn slurm_task_resubmitted_alone_needs_the_count() {
        // sbatch --array=3: an array of one task, id 3.
        let env = [(SLURM_TASK_ID, "3"), (SLURM_TASK_COUNT, "1"), (SLURM_TASK_MIN, "3"), (SLURM_TASK_MAX, "3")];
        let m = message(shard("auto", &env));
        assert!(m.contains("tasks 3-3") && m.contains("--shard auto/N"), "{m}");
        assert_eq!(shard("auto/4", &env).unwrap(), slice(3, 4));
        // sbatch --array=1,3: two tasks resubmitted, ids 1 and 3.
        let two = [(SLURM_TASK_ID, "3"), (SLURM_TASK_COUNT, "2"), (SLURM_TASK_MIN, "1"), (SLURM_TASK_MAX, "3")];
        assert_eq!(shard("auto/4", &two).unwrap(), slice(3, 4));
        let m = message(shard("auto/2", &env));
        assert!(m.contains("beyond the 2 slices"), "{m}");
    }

    #[test]
    fn slurm_arrays_that_are_not_one_to_n_are_refused() {
        let zero = [(SLURM_TASK_ID, "0"), (SLURM_TASK_COUNT, "4"), (SLURM_TASK_MIN, "0"), (SLURM_TASK_MAX, "3")];
        assert!(message(shard("auto", &zero)).contains("--array=1-N"));
        let shifted = [(SLURM_TASK_ID, "5"), (SLURM_TASK_COUNT, "4"), (SLURM_TASK_MIN, "5"), (SLURM_TASK_MAX, "8")];
        assert!(message(shard("auto", &shifted)).contains("tasks 5-8"));
        // --array=1-7:2 is tasks 1, 3, 5, 7.
        let stepped = [(SLURM_TASK_ID, "3"), (SLURM_TASK_COUNT, "4"), (SLURM_TASK_MIN, "1"), (SLURM_TASK_MAX, "7")];
        let m = message(shard("auto", &stepped));
        assert!(m.contains("stepped or sparse") && m.contains("SLURM_ARRAY_TASK_COUNT=4"), "{m}");
        let outside = [(SLURM_TASK_ID, "9"), (SLURM_TASK_MIN, "1"), (SLURM_TASK_MAX, "4")];
        assert!(message(shard("auto", &outside)).contains("outside"));
        let bare = [(SLURM_TASK_ID, "2")];
        let m = message(shard("auto", &bare));
        assert!(m.contains("SLURM_ARRAY_TASK_COUNT") && m.contains("--shard auto/N"), "{m}");
        assert_eq!(shard("auto/5", &bare).unwrap(), slice(2, 5));
        let m = message(shard("auto", &[(SLURM_TASK_ID, "two"), (SLURM_TASK_COUNT, "4")]));
        assert!(m.contains("SLURM_ARRAY_TASK_ID=`two`"), "{m}");
    }

    #[test]
    fn kubernetes_completion_index_is_zero_based_and_needs_the_count() {
        assert_eq!(shard("auto/16", &[(KUBERNETES_INDEX, "0")]).unwrap(), slice(1, 16));
        assert_eq!(shard("auto/16", &[(KUBERNETES_INDEX, "15")]).unwrap(), slice(16, 16));
        let m = message(shard("auto", &[(KUBERNETES_INDEX, "3")]));
        assert!(m.contains("JOB_COMPLETION_INDEX=3") && m.contains("--shard auto/N"), "{m}");
        assert!(message(shard("auto/16", &[(KUBERNETES_INDEX, "16")])).contains("0-based"));
    }

    #[test]
    fn no_array_in_the_environment_is_refused_naming_the_variables() {
        let m = message(shard("auto", &[]));
        assert!(m.contains("SLURM_ARRAY_TASK_ID") && m.contains("JOB_COMPLETION_INDEX") && m.contains("K/N"), "{m}");
        let m = message(shard("auto", &[("SLURM_JOB_ID", "77")]));
        assert!(m.contains("SLURM_JOB_ID=77") && m.contains("not an array"), "{m}");
        // An empty value is no value.
        assert!(message(shard("auto", &[(SLURM_TASK_ID, "")])).contains("no job-array index"));
        let m = message(shard("auto/4", &[(SLURM_TASK_ID, "1"), (KUBERNETES_INDEX, "0")]));
        assert!(m.contains("both"), "{m}");
    }

    #[test]
    fn an_empty_array_size_is_not_a_whole_number() {
        for var in [SLURM_TASK_COUNT, SLURM_TASK_MIN, SLURM_TASK_MAX] {
            let m = message(shard("auto", &[(SLURM_TASK_ID, "2"), (var, "")]));
            assert!(m.contains(&format!("{var}=``")) && m.contains("not a whole number"), "{var}: {m}");
        }
    }
}
