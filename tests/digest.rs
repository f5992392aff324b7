//! The rows of a 2000-landing default `configs/mars.toml` campaign, pinned
//! by a digest of every value (see `common::rows_digest`): refactors of the
//! config, model and case building must leave them bit-identical. A change
//! of the physics changes the digest on purpose; update [`DIGEST`] in the
//! same commit and say why.

mod common;

use envelope::config::Document;

/// Digest of the rows at the commit that last changed the physics or the
/// columns (the last: a pad on soil is not stepped again when its linear
/// response meets its soil law, and sliding its cone opposite the slip,
/// within the struts' friction agreement; against the build before, no
/// outcome of the 2000 moved, median relative change of the strokes, peak
/// g and margins 1e-7 to 6e-7, 95th percentile below 5e-5).
const DIGEST: u64 = 0xcffa_d1b7_56f8_4169;

#[test]
fn default_campaign_rows_are_pinned() {
    let doc = Document::load(&common::config_path("mars")).unwrap();
    let c = common::campaign(doc, 2000, None);
    let dir = tempfile::tempdir().unwrap();
    let (_, batches) = common::run_campaign(&c, dir.path(), 2);
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 2000);
    let digest = common::rows_digest(&batches);
    assert_eq!(digest, DIGEST, "rows digest {digest:#018x}");
}
