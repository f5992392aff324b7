//! One whole nominal landing of `configs/mars.toml` (rigid body, dt as
//! configured), and the same lander with its flexible center body
//! (`configs/mars-flexible.toml`, three modes) and with those modes switched
//! off. Landings per core-second = 1 / time per iteration.

use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use envelope::landing::simulate;

fn bench_config(c: &mut Criterion, name: &str, config: &str, sets: &[&str]) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(config);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let (_, model) = envelope::load_model(&path, &sets).expect("config loads");
    let r = simulate(&model, None);
    eprintln!(
        "{name}: {} steps at dt {} s, {:.3} s simulated, outcome {}",
        r.steps,
        model.sim.dt_s,
        r.simulated_time_s,
        r.outcome.name()
    );
    c.bench_function(name, |b| {
        b.iter(|| simulate(std::hint::black_box(&model), None))
    });
}

fn landings(c: &mut Criterion) {
    bench_config(c, "mars_nominal_landing", "configs/mars.toml", &[]);
    bench_config(
        c,
        "mars_flexible_landing",
        "configs/mars-flexible.toml",
        &[],
    );
    bench_config(
        c,
        "mars_flexible_config_rigid_landing",
        "configs/mars-flexible.toml",
        &["body.flexible.enabled=false"],
    );
}

criterion_group!(benches, landings);
criterion_main!(benches);
