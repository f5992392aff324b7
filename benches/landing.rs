//! One whole nominal landing of `configs/mars.toml` (rigid body, dt as
//! configured). Landings per core-second = 1 / time per iteration.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use envelope::landing::simulate;

fn nominal_landing(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/mars.toml");
    let (_, model) = envelope::load_model(&path, &[]).expect("mars config");
    let r = simulate(&model, None);
    eprintln!(
        "nominal mars landing: {} steps, {:.3} s simulated, outcome {}",
        r.steps,
        r.simulated_time_s,
        r.outcome.name()
    );
    c.bench_function("mars_nominal_landing", |b| {
        b.iter(|| simulate(std::hint::black_box(&model), None))
    });
}

criterion_group!(benches, nominal_landing);
criterion_main!(benches);
