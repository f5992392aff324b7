//! The rows of a 2000-landing default `configs/mars.toml` campaign, pinned
//! by a digest of every value (see `common::rows_digest`): refactors of the
//! config, model and case building must leave them bit-identical. A change
//! of the physics changes the digest on purpose; update [`DIGEST`] in the
//! same commit and say why.

mod common;

use envelope::config::Document;

/// Digest of the rows at the commit that last changed the physics or the
/// columns (the last: the column `contact_chatter`, issue 40; with it
/// left out the rows digest to the physics' last pin, 0xcffa_d1b7_56f8_4169:
/// a pad on soil is not stepped again when its linear response meets its
/// soil law, and sliding its cone opposite the slip, within the struts'
/// friction agreement).
const DIGEST: u64 = 0xb5dd_3739_4e5f_8006;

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
