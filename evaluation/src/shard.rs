//! Which part of the matrix a run takes: `--shard i/n`, or `--shard auto`
//! from the cluster scheduler's environment — a Slurm job array
//! (`SLURM_ARRAY_TASK_ID` with the count in `RAILQUAKE_SHARDS`, which the
//! job script of `campaign plan` exports so that a task resubmitted alone
//! (`sbatch --array=K`) keeps its shard; without it, with
//! `SLURM_ARRAY_TASK_MIN`/`_MAX` or `_COUNT`), or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX` with the
//! completions count in `JOB_COMPLETIONS`, which the manifest of
//! `campaign plan` sets). Shard k of n takes the cases whose index is
//! k mod n.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};

/// One shard: its 0-based index and the count.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl Shard {
    /// Its own directory under `out` (`shard-0002-of-0004` for the second of
    /// four), where `--shard auto` writes.
    pub fn dir(&self, out: &Path) -> PathBuf {
        out.join(format!("shard-{:04}-of-{:04}", self.index + 1, self.count))
    }

    /// Whether it takes case `case`.
    pub fn takes(&self, case: usize) -> bool {
        case % self.count == self.index
    }
}

/// `i/n` (1-based) or `auto` (from `env`, a variable's value by name).
pub fn parse(text: &str, env: impl Fn(&str) -> Option<String>) -> anyhow::Result<Shard> {
    if text.trim() == "auto" {
        return from_scheduler(env);
    }
    let parsed = text.split_once('/').and_then(|(i, n)| {
        Some((
            i.trim().parse::<usize>().ok()?,
            n.trim().parse::<usize>().ok()?,
        ))
    });
    match parsed {
        Some((i, n)) if n >= 1 && (1..=n).contains(&i) => Ok(Shard {
            index: i - 1,
            count: n,
        }),
        _ => bail!("--shard {text:?} is not i/n with 1 ≤ i ≤ n, nor auto"),
    }
}

/// The shard a Slurm array task or a Kubernetes Indexed Job's pod is.
fn from_scheduler(env: impl Fn(&str) -> Option<String>) -> anyhow::Result<Shard> {
    let number = |name: &str| -> anyhow::Result<Option<usize>> {
        env(name)
            .map(|v| {
                v.trim()
                    .parse::<usize>()
                    .with_context(|| format!("--shard auto: {name}={v:?} is not a count"))
            })
            .transpose()
    };
    let slurm = number("SLURM_ARRAY_TASK_ID")?;
    let k8s = number("JOB_COMPLETION_INDEX")?;
    let shard = match (slurm, k8s) {
        (Some(_), Some(_)) => bail!(
            "--shard auto: both SLURM_ARRAY_TASK_ID and JOB_COMPLETION_INDEX are set; which scheduler runs this?"
        ),
        (None, None) => bail!(
            "--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set; give --shard i/n"
        ),
        (Some(id), None) if env("RAILQUAKE_SHARDS").is_some() => {
            let count = number("RAILQUAKE_SHARDS")?.unwrap_or(0);
            (id, count)
        }
        (Some(id), None) => {
            if let Some(step) = number("SLURM_ARRAY_TASK_STEP")?.filter(|s| *s != 1) {
                bail!("--shard auto: the array's step is {step}; submit it with step 1 (--array=0-N)");
            }
            let min = number("SLURM_ARRAY_TASK_MIN")?;
            let max = number("SLURM_ARRAY_TASK_MAX")?;
            let count = number("SLURM_ARRAY_TASK_COUNT")?;
            let (min, count) = match (min, max, count) {
                (Some(lo), Some(hi), c) if hi >= lo => {
                    let n = hi - lo + 1;
                    if c.is_some_and(|c| c != n) {
                        bail!(
                            "--shard auto: SLURM_ARRAY_TASK_COUNT={} but MIN..MAX = {lo}..{hi} holds {n} tasks",
                            c.unwrap_or(0)
                        );
                    }
                    (lo, n)
                }
                (Some(lo), Some(hi), _) => {
                    bail!("--shard auto: SLURM_ARRAY_TASK_MAX={hi} is below SLURM_ARRAY_TASK_MIN={lo}")
                }
                (None, None, Some(c)) => (0, c),
                _ => bail!(
                    "--shard auto: SLURM_ARRAY_TASK_ID is set without SLURM_ARRAY_TASK_MIN and _MAX (or _COUNT)"
                ),
            };
            if id < min {
                bail!("--shard auto: SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}");
            }
            (id - min, count)
        }
        (None, Some(index)) => {
            let count = number("JOB_COMPLETIONS")?.context(
                "--shard auto: JOB_COMPLETION_INDEX is set without JOB_COMPLETIONS (the Job's completions; `campaign plan` sets it)",
            )?;
            (index, count)
        }
    };
    match shard {
        (_, 0) => bail!("--shard auto: the scheduler's task count is 0"),
        (index, count) if index >= count => bail!(
            "--shard auto: task index {index} is outside the {count} tasks the scheduler names"
        ),
        (index, count) => Ok(Shard { index, count }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    }

    #[test]
    fn explicit_shards_parse_and_bad_ones_are_refused() {
        let none = env(&[]);
        assert_eq!(parse("2/4", &none).unwrap(), Shard { index: 1, count: 4 });
        assert!(parse("5/4", &none).is_err());
        assert!(parse("0/4", &none).is_err());
        assert!(parse("x", &none).is_err());
    }

    /// A Slurm array 3-6 (MIN 3, MAX 6) is four shards; task 5 is the third.
    #[test]
    fn a_slurm_array_task_is_its_shard() {
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ];
        let s = parse("auto", env(&vars)).unwrap();
        assert_eq!(s, Shard { index: 2, count: 4 });
        assert!(s.takes(6) && !s.takes(5));
        assert_eq!(
            s.dir(Path::new("out")),
            PathBuf::from("out/shard-0003-of-0004")
        );
        let only_count = [
            ("SLURM_ARRAY_TASK_ID", "1"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
        ];
        assert_eq!(
            parse("auto", env(&only_count)).unwrap(),
            Shard { index: 1, count: 2 }
        );
    }

    /// A task resubmitted alone (`sbatch --array=2`: MIN = MAX = 2) keeps
    /// its shard by the plan's RAILQUAKE_SHARDS.
    #[test]
    fn a_task_resubmitted_alone_keeps_its_shard() {
        let vars = [
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_MIN", "2"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("RAILQUAKE_SHARDS", "4"),
        ];
        assert_eq!(
            parse("auto", env(&vars)).unwrap(),
            Shard { index: 2, count: 4 }
        );
        let beyond = [("SLURM_ARRAY_TASK_ID", "4"), ("RAILQUAKE_SHARDS", "4")];
        assert!(parse("auto", env(&beyond)).is_err());
    }

    #[test]
    fn a_kubernetes_indexed_job_pod_is_its_shard() {
        let vars = [("JOB_COMPLETION_INDEX", "0"), ("JOB_COMPLETIONS", "8")];
        assert_eq!(
            parse("auto", env(&vars)).unwrap(),
            Shard { index: 0, count: 8 }
        );
    }

    /// Each inconsistency is refused by name.
    #[test]
    fn inconsistent_scheduler_variables_are_refused() {
        let cases: [(&[(&str, &str)], &str); 7] = [
            (&[], "neither"),
            (
                &[("SLURM_ARRAY_TASK_ID", "1"), ("JOB_COMPLETION_INDEX", "1")],
                "both",
            ),
            (
                &[("SLURM_ARRAY_TASK_ID", "1")],
                "without SLURM_ARRAY_TASK_MIN",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "1"),
                    ("SLURM_ARRAY_TASK_MIN", "0"),
                    ("SLURM_ARRAY_TASK_MAX", "3"),
                    ("SLURM_ARRAY_TASK_COUNT", "5"),
                ],
                "holds 4 tasks",
            ),
            (
                &[
                    ("SLURM_ARRAY_TASK_ID", "7"),
                    ("SLURM_ARRAY_TASK_COUNT", "4"),
                ],
                "outside the 4 tasks",
            ),
            (&[("JOB_COMPLETION_INDEX", "2")], "without JOB_COMPLETIONS"),
            (&[("JOB_COMPLETION_INDEX", "two")], "is not a count"),
        ];
        for (vars, says) in cases {
            let e = parse("auto", env(vars)).unwrap_err().to_string();
            assert!(e.contains(says), "{vars:?}: {e}");
        }
    }
}
