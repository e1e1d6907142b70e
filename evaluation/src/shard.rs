//! Which part of the matrix a run takes: `--shard i/n`, or `--shard auto`
//! from the cluster scheduler's environment — a Slurm job array
//! (`SLURM_ARRAY_TASK_ID` with the count in `RAILQUAKE_SHARDS`, which the
//! job script of `campaign plan` exports so that a task resubmitted alone
//! (`sbatch --array=K`) keeps its shard; without it, with
//! `SLURM_ARRAY_TASK_MIN`/`_MAX` or `_COUNT`), or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX` with the
//! completions count in `JOB_COMPLETIONS`, which the manifest of
//! `campaign plan` sets). Shard k of n takes the cases whose index is
//! k mod n. A shard writes beside its output directory and replaces it
//! whole; a merge finds the shards' directories by their names.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde_json::Value;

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

/// A suffix no other run shares: this process, this instant.
pub fn unique() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("{}-{nanos}", std::process::id())
}

/// Where a shard's outputs are written before they replace `out`: beside
/// it, named for this run alone (two pods of one index never share it).
pub fn partial_dir(out: &Path) -> PathBuf {
    let name = out
        .file_name()
        .map_or_else(|| "campaign".into(), |n| n.to_string_lossy().into_owned());
    out.with_file_name(format!("{name}{PARTIAL}{}", unique()))
}

/// The infix of a shard's outputs being written.
pub const PARTIAL: &str = ".partial-";

/// A shard may replace `out` only if it is absent or a campaign's output
/// (a meta.json in it): never a directory of something else.
pub fn replaceable(out: &Path) -> anyhow::Result<()> {
    let empty = std::fs::read_dir(out).map_or(true, |mut d| d.next().is_none());
    if empty || out.join("meta.json").exists() {
        Ok(())
    } else {
        bail!(
            "--out {} holds something other than a campaign's output: a shard would replace it whole; give another directory",
            out.display()
        )
    }
}

/// Puts `new` in the place of `out`: an earlier run's directory is moved
/// aside under a name of this run's and then removed, so `out` is never
/// half of one run and half of another (it is absent for the instant
/// between the two renames; merge runs after the shards, `afterok`). A
/// leftover that cannot be removed is a warning, not a lost run.
pub fn replace_dir(new: &Path, out: &Path) -> anyhow::Result<()> {
    let old = out.with_file_name(format!(
        "{}.replaced-{}",
        out.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        unique()
    ));
    if out.exists() {
        std::fs::rename(out, &old)
            .with_context(|| format!("cannot move {} aside", out.display()))?;
    }
    std::fs::rename(new, out).with_context(|| format!("cannot put {} in place", out.display()))?;
    if old.exists() {
        if let Err(e) = std::fs::remove_dir_all(&old) {
            eprintln!("warning: cannot remove {}: {e}", old.display());
        }
    }
    Ok(())
}

/// Whether `name` is a shard directory's own name, `shard-NNNN-of-NNNN`.
pub fn is_shard_name(name: &str) -> bool {
    let b = name.as_bytes();
    b.len() == 18
        && name.starts_with("shard-")
        && &name[10..14] == "-of-"
        && b[6..10].iter().chain(&b[14..18]).all(u8::is_ascii_digit)
}

/// The shard directories named: each given directory, or if it holds no
/// meta.json, its `shard-NNNN-of-NNNN` directories. A shard that is only
/// being written (or was killed while it was) is refused by name; one
/// whose finished directory is there beside it is a stale leftover.
pub fn shard_dirs(given: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut dirs = Vec::new();
    for dir in given {
        if dir.join("meta.json").exists() {
            dirs.push(dir.clone());
            continue;
        }
        let entries =
            std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
        let mut found: Vec<PathBuf> = Vec::new();
        let mut partial: Vec<(String, PathBuf)> = Vec::new();
        for e in entries {
            let path = e?.path();
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some((base, _)) = name.split_once(PARTIAL) {
                partial.push((base.to_string(), path));
            } else if is_shard_name(&name) {
                anyhow::ensure!(
                    path.join("meta.json").exists(),
                    "{} is not a finished shard (no meta.json)",
                    path.display()
                );
                found.push(path);
            }
        }
        for (base, path) in partial {
            if !dir.join(&base).join("meta.json").exists() {
                bail!(
                    "{base} is missing: {} is that shard still being written, or killed while it was; wait for it, or re-run that shard",
                    path.display()
                );
            }
        }
        if found.is_empty() {
            bail!(
                "{} holds neither a campaign (meta.json) nor shard-NNNN-of-NNNN directories",
                dir.display()
            );
        }
        found.sort();
        dirs.extend(found);
    }
    Ok(dirs)
}

/// Shards merged back into one campaign.
pub struct Merged {
    /// The campaign's meta.json, without the shard's own field.
    pub meta: serde_json::Value,
    /// Every case's row, in case order.
    pub rows: Vec<crate::rows::CaseRow>,
    /// The sum of the shards' wall times \[s\].
    pub wall_s: f64,
}

/// Reads shard directories back into one campaign: the shards must come
/// from the same matrix (their meta.json equal but for the shard), each
/// hold all its own cases, and together hold each case once.
pub fn merge(shards: &[PathBuf]) -> anyhow::Result<Merged> {
    let mut meta: Option<Value> = None;
    let mut all: Vec<crate::rows::CaseRow> = Vec::new();
    let mut wall = 0.0;
    for dir in shards {
        let path = dir.join("meta.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let mut m: Value =
            serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        let own = m["shard"].take();
        let total = m["total_cases"].as_u64();
        match &meta {
            None => meta = Some(m),
            Some(first) if *first != m => {
                let differs: Vec<&String> = m
                    .as_object()
                    .into_iter()
                    .flatten()
                    .filter(|(k, v)| first.get(k.as_str()) != Some(v))
                    .map(|(k, _)| k)
                    .collect();
                bail!(
                    "{} belongs to a different campaign: its meta.json differs from {}'s in {differs:?}",
                    dir.display(),
                    shards[0].display()
                )
            }
            Some(_) => {}
        }
        let summary = std::fs::read_to_string(dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok());
        wall += summary
            .and_then(|s| s["wall_time_s"].as_f64())
            .unwrap_or(0.0);
        let mut rows = crate::rows::read(&dir.join("cases.csv"))?;
        crate::rows::read_timings(&dir.join("timings.csv"), &mut rows)?;
        if let (Some(i), Some(n), Some(total)) = (own[0].as_u64(), own[1].as_u64(), total) {
            let s = Shard {
                index: i.saturating_sub(1) as usize,
                count: n.max(1) as usize,
            };
            let expected = (0..total as usize).filter(|c| s.takes(*c)).count();
            if rows.len() != expected || rows.iter().any(|r| !s.takes(r.case)) {
                bail!(
                    "{} is a partial or foreign shard: shard {i}/{n} takes {expected} cases, it holds {} ({} not its own)",
                    dir.display(),
                    rows.len(),
                    rows.iter().filter(|r| !s.takes(r.case)).count()
                );
            }
        }
        all.extend(rows);
    }
    let meta = meta.context("no shards given")?;
    let total = meta["total_cases"]
        .as_u64()
        .context("meta.json has no total_cases")? as usize;
    all.sort_by_key(|r| r.case);
    each_case_once(&all, total)?;
    Ok(Merged {
        meta,
        rows: all,
        wall_s: wall,
    })
}

/// Refuses merged rows that miss a case of the matrix of `total`, hold one
/// twice, or hold one outside it.
fn each_case_once(rows: &[crate::rows::CaseRow], total: usize) -> anyhow::Result<()> {
    let mut seen = vec![false; total];
    for r in rows {
        match seen.get_mut(r.case) {
            Some(s) if !*s => *s = true,
            Some(_) => bail!("case {} appears in two shards", r.case),
            None => bail!("case {} is outside the matrix of {total}", r.case),
        }
    }
    let missing: Vec<usize> = (0..total).filter(|i| !seen[*i]).collect();
    if !missing.is_empty() {
        bail!(
            "{} of {total} cases are missing (first: {:?}); merge every shard",
            missing.len(),
            &missing[..missing.len().min(5)]
        );
    }
    Ok(())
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
