//! `envelope merge`: join shard folders.

use super::*;

pub fn cmd_merge(c: &Common, shards: &[PathBuf], force: bool) -> anyhow::Result<i32> {
    let out = c
        .out
        .clone()
        .ok_or_else(|| anyhow::anyhow!("merge needs --out DIR for the merged runs.parquet"))?;
    match envelope::campaign::merge(&out, shards, force) {
        Ok(s) => {
            outln!("merged {} shards: {} landings", shards.len(), s.landings);
            for (outcome, n) in &s.counts {
                outln!("  {outcome:<18} {n:>8}");
            }
            for f in &s.files {
                outln!("  wrote {}", f.display());
            }
            Ok(0)
        }
        Err(e) => Err(anyhow::anyhow!("merge: {e}")),
    }
}
