//! Run N nominal landings of a config (for profilers):
//! `cargo run --release --example profile_landing -- configs/mars.toml 50`.

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "configs/mars.toml".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(50);
    let (_, model) = envelope::load_model(std::path::Path::new(&path), &[])?;
    let start = std::time::Instant::now();
    let mut steps = 0;
    for _ in 0..n {
        steps += envelope::landing::simulate(&model, None).steps;
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{n} landings, {steps} steps, {:.2} ms/landing, {:.0} ns/step, {:.1} landings/core-s",
        1e3 * wall / n as f64,
        1e9 * wall / steps as f64,
        n as f64 / wall
    );
    Ok(())
}
