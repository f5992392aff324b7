//! Campaign costs: a batch of dispersed `mars` landings across the pool,
//! the per-case setup (sampling + setting the numbers on the typed config
//! and validating the model) and the per-chunk
//! write, so that the overhead per landing can be read off against the
//! landing itself (`benches/landing.rs`).

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use envelope::campaign::{self, Campaign, Overrides, RunOptions};
use envelope::config::Document;

fn campaign(samples: u64) -> Campaign {
    let doc = Document::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mars.toml"))
        .expect("mars config");
    Campaign::new(
        envelope::config::plan::StudyPlan::new(&doc).unwrap(),
        &Overrides {
            samples: Some(samples),
            seed: Some(1),
            ..Default::default()
        },
    )
    .expect("campaign")
}

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("campaign");
    g.sample_size(10);
    let small = campaign(64);
    let dir = tempfile::tempdir().expect("tempdir");
    for threads in [1, 2] {
        g.bench_function(format!("64_landings_{threads}_threads"), |b| {
            b.iter(|| {
                campaign::run(
                    &small,
                    &RunOptions {
                        out: dir.path().join(format!("t{threads}")),
                        threads,
                        quiet: true,
                        ..Default::default()
                    },
                )
                .expect("run")
            })
        });
    }
    let big = campaign(4096);
    let mut i = 0u64;
    g.bench_function("case_setup", |b| {
        b.iter(|| {
            i = (i + 1) % 4096;
            big.case_model(i).0.expect("model")
        })
    });
    g.finish();
}

criterion_group!(campaign_benches, benches);
criterion_main!(campaign_benches);
