//! The end of a landing: the verdicts, the outcome by the priority rule,
//! and the margins from the physical extremes.

use super::*;

impl Monitor {
    /// End-of-run verdicts, the outcome and the margins.
    pub fn finish(mut self, model: &Model, s: &LandingState, steps: u64) -> LandingResult {
        let settled = !self.settle_time_s.is_nan();
        let numeric = self.failed(Outcome::NumericalFailure);
        // Still outside the support polygon at the end: going over.
        if let Some((since, _)) = self.tip.outside_since {
            if !settled && !numeric && self.following_since.is_none() {
                self.flag(Outcome::TipOver, since);
            }
        }
        let terminal = Outcome::FAILURES
            .iter()
            .any(|m| m.terminal() && self.failed(*m));
        if !settled && !terminal {
            self.flag(Outcome::Unsettled, s.t);
        }
        let outcome = if numeric {
            Outcome::NumericalFailure
        } else {
            // FAILURES is in tie-break order: the first strictly earliest.
            let mut best: Option<(Outcome, f64)> = None;
            for (m, t) in self.first.iter() {
                if !t.is_nan() && best.is_none_or(|(_, b)| *t < b) {
                    best = Some((m, *t));
                }
            }
            best.map_or(Outcome::Stable, |(m, _)| m)
        };
        let flags = PerMode(self.first.0.map(|t| !t.is_nan()));
        let margins = if numeric {
            Margins::default()
        } else {
            self.margins(model, &flags)
        };
        debug_assert!(
            Outcome::with_margins().all(|m| margins.0[m].is_none_or(|v| (v < 0.0) == flags[m])),
            "margins {margins:?} against flags {flags:?}"
        );
        let body_z = s.q * Vector3::z();
        let max_fraction = self.max_stroke_fraction();
        let first_t = self.first.0.iter().copied().fold(f64::NAN, f64::min);
        let e_ref = model.lander.tip_reference_energy_j;
        LandingResult {
            outcome,
            flags,
            margins,
            failure_stage: self.failure_stage,
            first_failure_time_s: first_t,
            tip_time_s: self.first[Outcome::TipOver],
            settled,
            settle_time_s: self.settle_time_s,
            max_stroke_fraction: max_fraction,
            min_stability_margin_m: self.min_margin_m,
            min_stability_margin_deg: self.min_margin_rad.to_degrees(),
            tip_energy_margin_j: margins.0[Outcome::TipOver].map_or(f64::NAN, |m| m * e_ref),
            tip_reference_energy_j: e_ref,
            peak_cg_accel_g: self.peaks[0],
            peak_normal_accel_g: self.peaks[1],
            peak_longitudinal_accel_g: self.peaks[2],
            peak_transverse_accel_g: self.peaks[3],
            peak_lateral_accel_g: self.peaks[4],
            output_points: self.points.iter().map(|p| p.peaks).collect(),
            min_body_clearance_m: self.min_clearance_m,
            rocks_met: self.rocks_met.iter().filter(|&&m| m).count(),
            craters_met: self.craters_met.iter().filter(|&&m| m).count(),
            tallest_rock_under_pad_m: self
                .rocks_met
                .iter()
                .zip(&model.terrain.rocks)
                .filter(|(&m, _)| m)
                .map(|(_, r)| r.height_m)
                .fold(0.0, f64::max),
            tallest_rock_under_body_m: self.tallest_rock_under_body_m,
            first_contact_pad: self.first_contact_pad,
            net_slide_m: self.max_slide_m,
            final_tilt_deg: body_z.z.clamp(-1.0, 1.0).acos().to_degrees(),
            energy_error_fraction: self.max_residual_j / self.energy_scale_j,
            energy: self.energy,
            initial_kinetic_j: self.initial_kinetic_j,
            contact_changes: self.pads.iter().map(|p| p.stats.contact_changes).sum(),
            contact_chatter: self.pads.iter().map(|p| p.chatter()).sum(),
            steps,
            simulated_time_s: s.t,
            struts: self.struts,
            pads: self
                .pads
                .iter()
                .map(|p| PadStats {
                    chatter: p.chatter(),
                    ..p.stats
                })
                .collect(),
            interrupted: false,
        }
    }

    /// The largest stroke fraction over all struts.
    fn max_stroke_fraction(&self) -> f64 {
        self.struts
            .iter()
            .flat_map(|l| l.iter().map(|st| st.max_stroke_fraction))
            .fold(0.0, f64::max)
    }

    /// The margins of a landing that did not fail numerically, from the
    /// physical extremes (the tip-over margin's sign from the decision the
    /// watch took).
    fn margins(&self, model: &Model, flags: &PerMode<bool>) -> Margins {
        let l = &model.lander;
        let e_ref = l.tip_reference_energy_j;
        let mut m = Margins::default();
        m.0[Outcome::TipOver] = Some(if flags[Outcome::TipOver] {
            let crossing = self.tip.outside_since.map_or(0.0, |(_, k)| k);
            -crossing.max(TINY_TIP_FRACTION * e_ref) / e_ref
        } else {
            self.tip.min_potential_j / e_ref
        });
        let max_fraction = self.max_stroke_fraction();
        m.0[Outcome::StrokeExceedance] = Some(1.0 - max_fraction);
        m.0[Outcome::BodyContact] = l.rest_clearance_m.map(|c| self.min_clearance_m / c);
        let lim = &model.limits;
        if lim.max_normal_accel_g.is_finite() || lim.max_lateral_accel_g.is_finite() {
            m.0[Outcome::OverG] = Some(1.0 - self.worst_g_ratio);
        }
        m.0[Outcome::Sliding] = Some(1.0 - self.max_slide_m / lim.max_slide_m);
        m
    }
}
