//! One mode's walk over its levels: each level's points or chains landed,
//! or replayed from the level files on disk, then closed by the estimator.

use super::*;

/// One mode's subset simulation over the campaign's landings.
pub(super) struct ModeRun<'a> {
    pub(super) c: &'a Campaign,
    pub(super) plan: &'a Plan,
    /// The mode's index in the plan (its `sample_id` bits and stream).
    pub(super) index: usize,
    pub(super) mode: Criterion,
}

impl ModeRun<'_> {
    fn seed(&self) -> u64 {
        self.c.spec.seed ^ ((self.index as u64 + 1) << 32)
    }

    /// Level 0's point `k`: the campaign's sampler, `u = Φ⁻¹(v)`.
    fn level0(&self, k: usize) -> Vec<f64> {
        let dims = &self.c.spec.dims;
        let mut v = vec![0.5; dims.len()];
        let n = self.plan.settings.samples_per_level as u64;
        self.c.sampler.units(k as u64, n, self.c.spec.seed, &mut v);
        v.iter().map(|p| normal_quantile(*p)).collect()
    }

    /// Land the items `range` of a level (in parallel), in key order.
    pub(super) fn evaluate(&self, work: &Work, range: std::ops::Range<usize>) -> Vec<Record> {
        let records: Mutex<Vec<Record>> = Mutex::new(Vec::new());
        let g = |u: &[f64], key: Key| -> f64 {
            let inputs: Vec<f64> = self
                .c
                .spec
                .dims
                .iter()
                .zip(u)
                .enumerate()
                .map(|(j, (d, x))| self.c.scaled(j, d.quantile(normal_cdf(*x))))
                .collect();
            let mut ws = crate::landing::Workspace::default();
            let row = self
                .c
                .run_inputs(sample_id(self.index, key), inputs, &mut ws);
            let v = limit_state(self.mode, &row);
            records
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push((key, u.to_vec(), v, row));
            v
        };
        match work {
            Work::Points(_) => range.into_par_iter().for_each(|k| {
                let key = Key {
                    level: 0,
                    chain: k,
                    step: 0,
                };
                g(&self.level0(k), key);
            }),
            Work::Chains(p) => range.into_par_iter().for_each(|chain| {
                p.run_chain(chain, |u, step| {
                    let level = p.level;
                    g(u, Key { level, chain, step })
                });
            }),
        }
        let mut recs = records.into_inner().unwrap_or_else(|e| e.into_inner());
        recs.sort_by_key(|r| r.0);
        recs
    }

    /// A level's states from its evaluations: the chains rerun their
    /// proposals (cheap, no landing) and read each candidate's limit state
    /// from `evals`, which must hold exactly the candidates proposed, at
    /// exactly their coordinates: files of another campaign, or a missing
    /// or extra landing, are refused.
    fn replay(&self, work: &Work, evals: &Evaluations) -> Result<(Vec<Vec<Point>>, usize), String> {
        let mut used = 0;
        let mut bad: Option<String> = None;
        let mut look = |chain: usize, step: usize, u: &[f64]| -> f64 {
            used += 1;
            match evals.get(&(chain, step)) {
                Some((su, g)) if su.as_slice() == u => *g,
                found => {
                    bad.get_or_insert_with(|| {
                        format!(
                            "chain {chain} step {step} is {}",
                            if found.is_some() {
                                "at other coordinates than this campaign proposes"
                            } else {
                                "missing"
                            }
                        )
                    });
                    f64::INFINITY
                }
            }
        };
        let (chains, accepted) = match work {
            Work::Points(n) => {
                let chains = (0..*n)
                    .map(|k| {
                        let u = self.level0(k);
                        let g = look(k, 0, &u);
                        vec![(u, g)]
                    })
                    .collect();
                (chains, 0)
            }
            Work::Chains(p) => {
                let mut accepted = 0;
                let chains = (0..p.chains())
                    .map(|chain| {
                        let (states, a) = p.run_chain(chain, |u, step| look(chain, step, u));
                        accepted += a;
                        states
                    })
                    .collect();
                (chains, accepted)
            }
        };
        if let Some(b) = bad {
            return Err(b);
        }
        if used != evals.len() {
            return Err(format!("{} landings on disk, {used} proposed", evals.len()));
        }
        Ok((chains, accepted))
    }

    /// Walk the levels from 0: a level whose shards are all on disk is
    /// replayed from them; the first that is not, or level `target`
    /// whatever is on disk, is run by `missing` (`Ok(None)` stops the walk
    /// there). Returns the estimate when the walk closed it.
    pub(super) fn walk(
        &self,
        out: &Path,
        target: Option<usize>,
        mut missing: impl FnMut(&Work, &Path) -> crate::Result<Option<Vec<Record>>>,
        mut level_done: impl FnMut(usize, Vec<PathBuf>),
    ) -> crate::Result<Option<Estimate>> {
        let mut sub = Subset::new(self.seed(), &self.plan.settings);
        let mut plan: Option<LevelPlan> = None;
        loop {
            let work = match &plan {
                None => Work::Points(sub.level0_points()),
                Some(p) => Work::Chains(p),
            };
            let dir = level_dir(out, self.mode, work.level());
            let found = if target == Some(work.level()) {
                None
            } else {
                stored(self.c, &dir, (self.mode, work.level()))?
            };
            let (files, evals) = match found {
                Some(found) => found,
                None => match missing(&work, &dir)? {
                    None => return Ok(None),
                    Some(records) => {
                        let file = shard_file(&dir, (0, 1));
                        write_level(
                            self.c,
                            self.plan,
                            &file,
                            (self.index, work.level()),
                            &records,
                        )?;
                        let evals = records
                            .into_iter()
                            .map(|r| ((r.0.chain, r.0.step), (r.1, r.2)))
                            .collect();
                        (vec![file], evals)
                    }
                },
            };
            let (chains, accepted) = self.replay(&work, &evals).map_err(|e| {
                crate::err!(
                    Folder,
                    "{}: {e}: these files are not this campaign's level {} (another config, seed \
                     or version): rerun without --shard with --force to replace {}",
                    dir.display(),
                    work.level(),
                    out.join("levels").display()
                )
            })?;
            level_done(work.level(), files);
            match sub.close(chains, accepted) {
                Next::Done(e) => return Ok(Some(e)),
                Next::Level(p) => plan = Some(p),
            }
        }
    }
}

/// Whether level file `f` (in `dir`) is the one this campaign wrote, by
/// its digest: a file of another config or seed is refused; a missing
/// digest or a changed file is named, moved aside into `dir/rejected/`,
/// and `false` (the level is redone).
fn verified_level(
    c: &Campaign,
    dir: &Path,
    f: &Path,
    (mode, level): (Criterion, usize),
) -> crate::Result<bool> {
    let why = match crate::io::folder::read_digest(f) {
        Err(why) => why,
        Ok(d) => {
            let expected = level_expected(c, mode, level, d.rows);
            if d.run != expected.run || d.seed != expected.seed {
                crate::bail!(
                    Folder,
                    "{} is from another config or seed: rerun without --shard with --force to \
                     replace its folder's levels, or use another --out",
                    f.display()
                );
            }
            match d.verify(f, &expected) {
                Ok(()) => return Ok(true),
                Err(why) => why,
            }
        }
    };
    crate::io::folder::reject(dir, f, &why)?;
    Ok(false)
}

/// A level's complete set of shard files in `dir` (the smallest `N` with
/// every `K` of `N` present), in `K` order, and their evaluations; `None`
/// when no set is complete. A file of another config or seed is refused;
/// one whose digest is missing or does not match (changed, truncated) is
/// named and moved aside into `dir/rejected/`, and the level is `None`
/// (redone).
pub(super) fn stored(
    c: &Campaign,
    dir: &Path,
    (mode, level): (Criterion, usize),
) -> crate::Result<Option<(Vec<PathBuf>, Evaluations)>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(None);
    };
    let mut sets: std::collections::BTreeMap<u64, Vec<u64>> = Default::default();
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let parsed = name
            .strip_prefix("shard_")
            .and_then(|s| s.strip_suffix(".parquet"))
            .and_then(|s| s.split_once("_of_"))
            .and_then(|(k, n)| Some((k.parse::<u64>().ok()?, n.parse::<u64>().ok()?)));
        if let Some((k, n)) = parsed.filter(|(k, n)| (1..=*n).contains(k)) {
            sets.entry(n).or_default().push(k - 1);
        }
    }
    let Some(n) = sets
        .iter()
        .find(|(n, ks)| {
            let mut ks = (*ks).clone();
            ks.sort_unstable();
            ks.dedup();
            ks.len() as u64 == **n
        })
        .map(|(n, _)| *n)
    else {
        return Ok(None);
    };
    let files: Vec<PathBuf> = (0..n).map(|k| shard_file(dir, (k, n))).collect();
    for f in &files {
        if !verified_level(c, dir, f, (mode, level))? {
            return Ok(None);
        }
    }
    let mut evals = Evaluations::new();
    // Each file's digest, verified above, names this campaign's config and
    // seed: its footer needs no second look.
    for f in &files {
        for b in crate::io::parquet::read_all(f)? {
            let name = f.to_string_lossy();
            let chain = crate::io::parquet::column::<UInt64Array>(&b, "chain", &name)?;
            let step = crate::io::parquet::column::<UInt64Array>(&b, "step", &name)?;
            let g = crate::io::parquet::column::<Float64Array>(&b, "limit_state", &name)?;
            let us = c
                .spec
                .dims
                .iter()
                .map(|d| {
                    crate::io::parquet::column::<Float64Array>(&b, &format!("u.{}", d.key), &name)
                })
                .collect::<crate::Result<Vec<_>>>()?;
            for i in 0..b.num_rows() {
                let u = us.iter().map(|a| a.value(i)).collect();
                let key = (chain.value(i) as usize, step.value(i) as usize);
                evals.insert(key, (u, g.value(i)));
            }
        }
    }
    Ok(Some((files, evals)))
}
