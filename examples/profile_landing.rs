//! Run N landings of a config (for profilers and the speed figures):
//! `cargo run --release --example profile_landing -- configs/mars.toml 50`
//! runs the nominal landing N times; add `dispersed` to run the campaign's
//! first N sampled cases instead (one thread, no output written).

use envelope::campaign::{Campaign, Overrides};
use envelope::config::Document;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args.next().unwrap_or_else(|| "configs/mars.toml".into());
    let n: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(50);
    let dispersed = args.next().as_deref() == Some("dispersed");
    let path = std::path::Path::new(&path);
    let models: Vec<envelope::Model> = if dispersed {
        let campaign = Campaign::new(
            envelope::config::plan::StudyPlan::new(&Document::load(path)?)?,
            &Overrides::default(),
        )?;
        (0..n as u64)
            .map(|i| campaign.case_model(i).0)
            .collect::<Result<_, _>>()?
    } else {
        vec![envelope::load_model(path, &[])?.1]
    };
    let start = std::time::Instant::now();
    let (mut steps, mut failures) = (0, 0);
    for i in 0..n {
        let r = envelope::landing::simulate(&models[i % models.len()], None);
        steps += r.steps;
        failures += usize::from(r.outcome == envelope::landing::outcome::Outcome::NumericalFailure);
    }
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{n} landings, {steps} steps, {failures} numerical failures, {:.2} ms/landing, {:.0} ns/step, {:.1} landings/core-s",
        1e3 * wall / n as f64,
        1e9 * wall / steps as f64,
        n as f64 / wall
    );
    Ok(())
}
