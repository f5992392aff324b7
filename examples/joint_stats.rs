//! The joint solve's convergence over a campaign's first cases (issue 40's
//! figures): `cargo run --release --example joint_stats --
//! configs/friction-leg.toml 30 1.0` steps each of the first 30 sampled
//! cases for 1.0 s and prints, over the steps the joint solve ran, its
//! Newton iterations and Tresca rounds per solve, the most iterations and
//! rounds of one solve, the worst residual and how many solves took 1, 2, … 7 or
//! more rounds.

use envelope::campaign::{Campaign, Overrides};
use envelope::config::plan::StudyPlan;
use envelope::config::Document;
use envelope::landing::{self, initial_state, Workspace};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .unwrap_or_else(|| "configs/friction-leg.toml".into());
    let cases: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(30);
    let seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let plan = StudyPlan::new(&Document::load(std::path::Path::new(&path))?)?;
    let campaign = Campaign::new(plan, &Overrides::default())?;
    let (mut steps, mut solves, mut iterations, mut rounds) = (0u64, 0u64, 0u64, 0u64);
    let (mut most, mut most_rounds, mut worst) = (0usize, 0usize, 0.0f64);
    let mut by_rounds = [0u64; 7];
    for i in 0..cases {
        let model = campaign.case_model(i).0?;
        let mut s = initial_state(&model);
        let mut ws = Workspace::for_model(&model);
        for _ in 0..(seconds / model.sim.dt_s) as usize {
            landing::step(&model, &mut s, &mut ws);
            steps += 1;
            let r = ws.joint_report;
            if r.rounds == 0 {
                continue;
            }
            solves += 1;
            iterations += r.iterations as u64;
            rounds += r.rounds as u64;
            most = most.max(r.iterations);
            most_rounds = most_rounds.max(r.rounds);
            worst = worst.max(r.residual_mps);
            by_rounds[r.rounds.min(7) - 1] += 1;
        }
    }
    let per = |n: u64| n as f64 / solves.max(1) as f64;
    println!(
        "{steps} steps, {solves} joint solves: {:.2} Newton iterations and {:.2} Tresca rounds per solve, at most {most} iterations and {most_rounds} rounds, worst residual {worst:.2e} m/s; solves by rounds (1..7+): {by_rounds:?}",
        per(iterations),
        per(rounds)
    );
    Ok(())
}
