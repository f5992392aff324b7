//! Axial elastic-plastic strut law of the paper's Fig. 3, plus velocity and
//! friction loads.
//!
//! Sign convention: stroke `s` is positive in compression (the strut
//! shortens), and so is the load `F` (a compressive load pushes the strut's
//! ends apart).
//!
//! The law is a one-dimensional elastic-plastic spring with two plastic
//! internal variables, the honeycomb consumed in compression `c` and in
//! tension `t` (both never decrease: consumed honeycomb never recovers):
//!
//! ```text
//! F_elastic = k (s - c + t)
//! ```
//!
//! Each direction has a list of stages in series, stage `i` crushing at a
//! constant load `P_i` while its consumed plastic stroke lies in
//! `[end_{i-1}, end_i)`. A trial load above the current stage's crush load
//! is returned to it by plastic flow; when a stage is used up, the load rises
//! elastically again until the next stage's crush load (Fig. 3, point 7).
//! Unloading and reloading from any point follow the elastic slope. Past the
//! available stroke the strut bottoms out on a stiff elastic stop.
//!
//! On top of the path-dependent load come the paper's rate terms: a load
//! proportional to the stroke velocity, one proportional to its cube (sign
//! kept: binding friction of the cantilever main strut) and a constant
//! (Coulomb) friction load, exact: it holds the strut at rest under any
//! load up to `friction_n` and opposes stroking with it otherwise, decided
//! within the step by the landing (`landing::stages`).

/// Relative slack, dimensionless, at which a strut's force counts as at
/// its stage's crush load.
const CRUSH_LOAD_ROUND_OFF: f64 = 1e-9;

/// One honeycomb stage: constant crush load until the consumed plastic stroke
/// reaches `end_stroke_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage {
    /// Crush load of the stage, N (positive magnitude in both directions).
    pub crush_load_n: f64,
    /// Consumed plastic stroke at which the stage is used up, m (cumulative
    /// over stages, strictly increasing).
    pub end_stroke_m: f64,
}

/// Parameters of one strut (immutable, shared read-only).
#[derive(Debug, Clone, PartialEq)]
pub struct StrutLaw {
    /// Elastic slope, N/m.
    pub stiffness_n_per_m: f64,
    /// Compression stages, in order of consumed stroke.
    pub compression: Vec<Stage>,
    /// Tension (extension) stages, in order of consumed stroke.
    pub tension: Vec<Stage>,
    /// Available stroke in compression before the strut bottoms out, m.
    pub stroke_compression_m: f64,
    /// Available stroke in extension before the strut tops out, m.
    pub stroke_extension_m: f64,
    /// Stiffness of the mechanical stop beyond the available stroke, N/m.
    pub bottoming_stiffness_n_per_m: f64,
    /// Load proportional to stroke velocity, N·s/m.
    pub damping_n_s_per_m: f64,
    /// Orifice damping: load `c₂ v |v|`, growing with the square of the
    /// stroke velocity and opposing it (a hydraulic shock absorber's
    /// orifice, Surveyor's legs), N·s²/m².
    pub quadratic_damping_n_s2_per_m2: f64,
    /// Load proportional to the cube of the stroke velocity, N·s³/m³.
    pub cubic_damping_n_s3_per_m3: f64,
    /// Structural damping of the elastic deformation, N·s/m (acts while
    /// the strut deforms elastically, not while a stage crushes).
    pub elastic_damping_n_s_per_m: f64,
    /// Coulomb friction load opposing stroking (held up to it at rest), N.
    pub friction_n: f64,
}

/// Plastic memory of one strut (small, per landing).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrutState {
    /// Honeycomb consumed in compression, m.
    pub crushed_compression_m: f64,
    /// Honeycomb consumed in tension, m.
    pub crushed_tension_m: f64,
}

/// The load split the energy bookkeeping needs.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StrutLoad {
    /// Path-dependent load (elastic-plastic law and the stop), N.
    pub law_n: f64,
    /// Rate-dependent load (viscous, orifice, cubic, friction), N.
    pub rate_n: f64,
}

impl StrutLoad {
    /// Total axial load, N (compression positive).
    pub fn total(&self) -> f64 {
        self.law_n + self.rate_n
    }
}

impl StrutLaw {
    /// A strut that is elastic only, with the given slope and generous stroke.
    pub fn elastic(stiffness_n_per_m: f64) -> Self {
        StrutLaw {
            stiffness_n_per_m,
            compression: Vec::new(),
            tension: Vec::new(),
            stroke_compression_m: f64::INFINITY,
            stroke_extension_m: f64::INFINITY,
            bottoming_stiffness_n_per_m: 0.0,
            damping_n_s_per_m: 0.0,
            quadratic_damping_n_s2_per_m2: 0.0,
            cubic_damping_n_s3_per_m3: 0.0,
            elastic_damping_n_s_per_m: 0.0,
            friction_n: 0.0,
        }
    }

    /// Elastic-plastic load at stroke `s` (m), updating the plastic memory.
    ///
    /// state ⇒ (load, new state). Allocation-free; cost is one pass over
    /// the unconsumed stages.
    pub fn law_load(&self, state: &mut StrutState, s: f64) -> f64 {
        let k = self.stiffness_n_per_m;
        let mut f = k * (s - state.crushed_compression_m + state.crushed_tension_m);
        if f > 0.0 {
            f = flow(
                &self.compression,
                &mut state.crushed_compression_m,
                f,
                s + state.crushed_tension_m,
                k,
            );
        } else if f < 0.0 {
            f = -flow(
                &self.tension,
                &mut state.crushed_tension_m,
                -f,
                -s + state.crushed_compression_m,
                k,
            );
        }
        f + self.stop_load(s)
    }

    /// As [`StrutLaw::law_load`], also returning the tangent slope dF/ds
    /// (N/m): zero on a crush plateau (the load at the crush load of a stage
    /// that is not used up; continued crushing is assumed there, the
    /// horizontal portion of Fig. 3), the elastic slope otherwise (elastic
    /// rise, unloading, reloading), plus the stop's slope past the available
    /// stroke. This is the elastic stiffness a static (finite-element) gear
    /// analysis needs.
    pub fn law_load_tangent(&self, state: &mut StrutState, s: f64) -> (f64, f64) {
        let f = self.law_load(state, s);
        let law = f - self.stop_load(s);
        let crushing = (law > 0.0
            && on_plateau(&self.compression, state.crushed_compression_m, law))
            || (law < 0.0 && on_plateau(&self.tension, state.crushed_tension_m, -law));
        let elastic = if crushing {
            0.0
        } else {
            self.stiffness_n_per_m
        };
        let stop = if self.exceeded(s) {
            self.bottoming_stiffness_n_per_m
        } else {
            0.0
        };
        (f, elastic + stop)
    }

    /// Energy dissipated by crushing honeycomb so far, J: each stage's crush
    /// load times the stroke consumed within it, both directions.
    pub fn plastic_energy(&self, state: &StrutState) -> f64 {
        consumed_energy(&self.compression, state.crushed_compression_m)
            + consumed_energy(&self.tension, state.crushed_tension_m)
    }

    /// Load of the mechanical stop at stroke `s`, N (zero inside the
    /// available stroke).
    pub fn stop_load(&self, s: f64) -> f64 {
        if s > self.stroke_compression_m {
            self.bottoming_stiffness_n_per_m * (s - self.stroke_compression_m)
        } else if s < -self.stroke_extension_m {
            self.bottoming_stiffness_n_per_m * (s + self.stroke_extension_m)
        } else {
            0.0
        }
    }

    /// Viscous load at stroke velocity `v` (m/s, compression positive): the
    /// linear, quadratic (orifice, sign-preserving) and cubic terms. The Coulomb friction is set-valued (it holds
    /// any load up to `friction_n` at rest) and is decided within the step
    /// by the landing's friction stage, not here.
    pub fn rate_load(&self, v: f64) -> f64 {
        self.damping_n_s_per_m * v
            + self.quadratic_damping_n_s2_per_m2 * v * v.abs()
            + self.cubic_damping_n_s3_per_m3 * v * v * v
    }

    /// The viscous load's slope in the stroke velocity `v`, N·s/m.
    pub fn rate_slope(&self, v: f64) -> f64 {
        self.damping_n_s_per_m
            + 2.0 * self.quadratic_damping_n_s2_per_m2 * v.abs()
            + 3.0 * self.cubic_damping_n_s3_per_m3 * v * v
    }

    /// Full load at stroke `s` and stroke velocity `v`, updating the memory.
    pub fn load(&self, state: &mut StrutState, s: f64, v: f64) -> StrutLoad {
        StrutLoad {
            law_n: self.law_load(state, s),
            rate_n: self.rate_load(v),
        }
    }

    /// As [`StrutLaw::load`], also returning the slopes the implicit step
    /// needs: `(load, ∂F/∂s, ∂F/∂ṡ)`. The stroke slope is the law's tangent
    /// ([`StrutLaw::law_load_tangent`]); the rate slope that of the
    /// viscous and cubic terms.
    pub fn load_slopes(&self, state: &mut StrutState, s: f64, v: f64) -> (StrutLoad, f64, f64) {
        let (law_n, k) = self.law_load_tangent(state, s);
        let elastic = self.elastic_damping(k);
        let c = self.rate_slope(v) + elastic;
        let load = StrutLoad {
            law_n,
            rate_n: self.rate_load(v) + elastic * v,
        };
        (load, k, c)
    }

    /// The structural damping that acts at a law tangent `k`: the elastic
    /// damper while the strut deforms elastically (`k > 0`), none on a
    /// crush plateau, where the elastic deformation holds at the crush
    /// load and the honeycomb takes the stroke (a Kelvin–Voigt element in
    /// series with the crushing slider), N·s/m.
    pub fn elastic_damping(&self, k: f64) -> f64 {
        if k > 0.0 {
            self.elastic_damping_n_s_per_m
        } else {
            0.0
        }
    }

    /// Whether stroke `s` lies beyond the available stroke either way.
    pub fn exceeded(&self, s: f64) -> bool {
        s > self.stroke_compression_m || s < -self.stroke_extension_m
    }

    /// Elastic energy stored at stroke `s` with the given memory, J.
    pub fn stored_energy(&self, state: &StrutState, s: f64) -> f64 {
        let e = s - state.crushed_compression_m + state.crushed_tension_m;
        let stop = self.stop_load(s);
        let stop_energy = if self.bottoming_stiffness_n_per_m > 0.0 {
            0.5 * stop * stop / self.bottoming_stiffness_n_per_m
        } else {
            0.0
        };
        0.5 * self.stiffness_n_per_m * e * e + stop_energy
    }

    /// Crush energy capacity in compression: the area under the crush
    /// plateaus up to the available stroke, J.
    pub fn compression_capacity_j(&self) -> f64 {
        consumed_energy(&self.compression, self.stroke_compression_m)
    }

    /// Crush energy capacity in tension, J.
    pub fn tension_capacity_j(&self) -> f64 {
        consumed_energy(&self.tension, self.stroke_extension_m)
    }
}

/// Plastic return for one direction, all quantities as positive magnitudes.
///
/// `f` is the elastic trial load, `reach` the stroke measured from the
/// direction's own origin (so that `f = k (reach - consumed)`).
fn flow(stages: &[Stage], consumed: &mut f64, mut f: f64, reach: f64, k: f64) -> f64 {
    for stage in stages {
        if *consumed >= stage.end_stroke_m {
            continue;
        }
        if f <= stage.crush_load_n {
            break;
        }
        let target = reach - stage.crush_load_n / k;
        if target <= stage.end_stroke_m {
            *consumed = target;
            return stage.crush_load_n;
        }
        *consumed = stage.end_stroke_m;
        f = k * (reach - *consumed);
    }
    f
}

/// Whether a load magnitude `f` sits on the crush plateau of the stage that
/// `consumed` lies in (a used-up stage's end is the next stage's elastic
/// rise, not a plateau).
fn on_plateau(stages: &[Stage], consumed: f64, f: f64) -> bool {
    let mut start = 0.0;
    for stage in stages {
        if consumed >= start && consumed < stage.end_stroke_m {
            return (f - stage.crush_load_n).abs() <= CRUSH_LOAD_ROUND_OFF * stage.crush_load_n;
        }
        start = stage.end_stroke_m;
    }
    false
}

/// Crush energy of the stages up to a consumed plastic stroke, J (at the
/// available stroke: the capacity).
fn consumed_energy(stages: &[Stage], consumed: f64) -> f64 {
    let mut start = 0.0;
    let mut energy = 0.0;
    for stage in stages {
        let end = stage.end_stroke_m.min(consumed);
        if end > start {
            energy += stage.crush_load_n * (end - start);
        }
        start = stage.end_stroke_m;
    }
    energy
}

#[cfg(test)]
mod tests {
    //! Scripted stroke histories through every sequence of Fig. 3.
    use super::*;

    fn fig3() -> StrutLaw {
        StrutLaw {
            compression: vec![
                Stage {
                    crush_load_n: 1000.0,
                    end_stroke_m: 0.10,
                },
                Stage {
                    crush_load_n: 2000.0,
                    end_stroke_m: 0.20,
                },
            ],
            tension: vec![Stage {
                crush_load_n: 500.0,
                end_stroke_m: 0.05,
            }],
            stroke_compression_m: 0.25,
            stroke_extension_m: 0.10,
            bottoming_stiffness_n_per_m: 1e7,
            ..StrutLaw::elastic(1e5)
        }
    }

    /// Drive the law along a piecewise-linear stroke path in fine steps and
    /// integrate the work with the trapezoid rule.
    fn drive(law: &StrutLaw, st: &mut StrutState, path: &[f64]) -> (f64, f64) {
        let mut s0 = path[0];
        let mut f0 = law.law_load(st, s0);
        let mut work = 0.0;
        for w in path.windows(2) {
            let n = 2000;
            for i in 1..=n {
                let s = w[0] + (w[1] - w[0]) * i as f64 / n as f64;
                let f = law.law_load(st, s);
                work += 0.5 * (f + f0) * (s - s0);
                s0 = s;
                f0 = f;
            }
        }
        (f0, work)
    }

    #[test]
    fn elastic_rise_to_first_crush_load() {
        let law = fig3();
        let mut st = StrutState::default();
        assert!((law.law_load(&mut st, 0.005) - 500.0).abs() < 1e-9);
        assert!((law.law_load(&mut st, 0.01) - 1000.0).abs() < 1e-9);
        assert_eq!(st.crushed_compression_m, 0.0);
        // Point 1 to point 2: constant crush load, honeycomb consumed.
        assert!((law.law_load(&mut st, 0.05) - 1000.0).abs() < 1e-9);
        assert!((st.crushed_compression_m - 0.04).abs() < 1e-12);
    }

    #[test]
    fn unload_reload_and_tension_crush() {
        let law = fig3();
        let mut st = StrutState::default();
        law.law_load(&mut st, 0.05); // crushed 0.04
                                     // Unload elastically (point 2 to 3): slope k from the plastic set.
        assert!((law.law_load(&mut st, 0.045) - 500.0).abs() < 1e-9);
        assert!(law.law_load(&mut st, 0.04).abs() < 1e-9);
        // Into tension until the tension crush load, then tension crushing.
        assert!((law.law_load(&mut st, 0.035) + 500.0).abs() < 1e-9);
        assert!((law.law_load(&mut st, 0.02) + 500.0).abs() < 1e-9);
        assert!((st.crushed_tension_m - 0.015).abs() < 1e-12);
        // Reload: elastic again from the new set, no stroke recovered.
        assert!((law.law_load(&mut st, 0.030) - 500.0).abs() < 1e-9);
        assert!((law.law_load(&mut st, 0.06) - 1000.0).abs() < 1e-9);
        // Compression memory is never recovered.
        assert!(st.crushed_compression_m > 0.04);
    }

    #[test]
    fn stage_change_has_an_elastic_rise() {
        let law = fig3();
        let mut st = StrutState::default();
        // Reach the end of stage 1 at plastic stroke 0.10: s = 0.11.
        assert!((law.law_load(&mut st, 0.11) - 1000.0).abs() < 1e-9);
        // Point 7: elastic rise towards 2000 N over 0.01 m.
        assert!((law.law_load(&mut st, 0.115) - 1500.0).abs() < 1e-9);
        assert!((law.law_load(&mut st, 0.13) - 2000.0).abs() < 1e-9);
        assert!((st.crushed_compression_m - 0.11).abs() < 1e-12);
        // All honeycomb consumed at plastic 0.20, i.e. s = 0.22; then elastic
        // again, and past the 0.25 m available stroke the stop engages.
        assert!((law.law_load(&mut st, 0.22) - 2000.0).abs() < 1e-9);
        assert!((law.law_load(&mut st, 0.23) - 3000.0).abs() < 1e-9);
        let f = law.law_load(&mut st, 0.251);
        assert!((f - (1e5 * 0.051 + 1e7 * 0.001)).abs() < 1e-6, "{f}");
        assert!(law.exceeded(0.251));
    }

    #[test]
    fn work_equals_plastic_plus_stored_energy() {
        let law = fig3();
        let mut st = StrutState::default();
        let path = [0.0, 0.05, 0.02, 0.15, 0.10, 0.0, -0.03, 0.12];
        let (_, work) = drive(&law, &mut st, &path);
        // Plastic energy: compression consumed at each stage's load, tension
        // at its load.
        let c = st.crushed_compression_m;
        let plastic_c = 1000.0 * c.min(0.10) + 2000.0 * (c - 0.10).max(0.0);
        let plastic_t = 500.0 * st.crushed_tension_m;
        assert!((law.plastic_energy(&st) - plastic_c - plastic_t).abs() < 1e-9);
        let stored = law.stored_energy(&st, 0.12);
        let expected = plastic_c + plastic_t + stored;
        assert!(
            (work - expected).abs() < 1e-6 * expected,
            "work {work} expected {expected}"
        );
        assert!(st.crushed_tension_m > 0.0 && c > 0.10);
    }

    #[test]
    fn rate_terms_keep_sign() {
        let law = StrutLaw {
            damping_n_s_per_m: 10.0,
            cubic_damping_n_s3_per_m3: 100.0,
            friction_n: 50.0,
            ..StrutLaw::elastic(1.0)
        };
        let up = law.rate_load(2.0);
        let down = law.rate_load(-2.0);
        // The friction is set-valued and not part of the rate load.
        assert!((up - (20.0 + 800.0)).abs() < 1e-9);
        assert!((down + up).abs() < 1e-9);
        assert!(law.rate_load(0.0).abs() < 1e-12);
    }

    /// Orifice damping, `c₂ v |v|`: the square of the rate, opposing it in
    /// both directions; its rate slope is `2 c₂ |v|` (a central
    /// difference); and a strut driven at constant rate `v` over a stroke
    /// `L` dissipates `c₂ v² L`, the hydraulic absorber's work.
    #[test]
    fn orifice_damping_grows_with_the_square_and_keeps_sign() {
        let law = StrutLaw {
            quadratic_damping_n_s2_per_m2: 400.0,
            ..StrutLaw::elastic(1.0)
        };
        assert!((law.rate_load(3.0) - 3600.0).abs() < 1e-9);
        assert!((law.rate_load(-3.0) + 3600.0).abs() < 1e-9);
        let mut st = StrutState::default();
        for v in [-2.0, -0.5, 0.7, 2.5] {
            let (_, _, c) = law.load_slopes(&mut st, 0.0, v);
            let h = 1e-6;
            let numeric = (law.rate_load(v + h) - law.rate_load(v - h)) / (2.0 * h);
            assert!(
                (c - numeric).abs() < 1e-5 * numeric.abs(),
                "{v}: {c} vs {numeric}"
            );
        }
        let (v, stroke, n) = (2.0, 0.3, 3000);
        let dt = stroke / v / n as f64;
        let work: f64 = (0..n).map(|_| law.rate_load(v) * v * dt).sum();
        assert!((work - 400.0 * v * v * stroke).abs() < 1e-9 * work);
    }

    #[test]
    fn tangent_is_zero_on_a_plateau_and_elastic_elsewhere() {
        let law = fig3();
        let mut st = StrutState::default();
        assert_eq!(law.law_load_tangent(&mut st, 0.005).1, 1e5);
        // Crushing on stage 1.
        assert_eq!(law.law_load_tangent(&mut st, 0.05).1, 0.0);
        // At rest on the plateau crushing is assumed to continue.
        assert_eq!(law.law_load_tangent(&mut st, 0.05).1, 0.0);
        // Unloading from the plateau is elastic.
        assert_eq!(law.law_load_tangent(&mut st, 0.045).1, 1e5);
        // The elastic rise after stage 1 is used up (point 7).
        let mut st = StrutState::default();
        assert_eq!(law.law_load_tangent(&mut st, 0.115).1, 1e5);
        // Tension plateau.
        let mut st = StrutState::default();
        assert_eq!(law.law_load_tangent(&mut st, -0.02).1, 0.0);
        // Past the stop the stop's slope adds.
        let mut st = StrutState::default();
        assert_eq!(law.law_load_tangent(&mut st, 0.26).1, 1e5 + 1e7);
    }

    /// The structural damper acts on the elastic deformation only: on the
    /// elastic rise and unloading it adds `c v`; while a stage crushes it
    /// adds nothing (the crush load is unchanged).
    #[test]
    fn elastic_damping_acts_off_the_crush_plateau_only() {
        let law = StrutLaw {
            elastic_damping_n_s_per_m: 500.0,
            ..fig3()
        };
        let mut st = StrutState::default();
        let (rise, k, c) = law.load_slopes(&mut st, 0.005, 2.0);
        assert!((rise.rate_n - 1000.0).abs() < 1e-9 && k > 0.0 && (c - 500.0).abs() < 1e-12);
        let (crush, k, c) = law.load_slopes(&mut st, 0.05, 2.0);
        assert_eq!((crush.law_n, crush.rate_n, k, c), (1000.0, 0.0, 0.0, 0.0));
        let (unload, _, c) = law.load_slopes(&mut st, 0.045, -1.0);
        assert!((unload.rate_n + 500.0).abs() < 1e-9 && c == 500.0);
    }

    #[test]
    fn capacity_is_area_under_plateaus() {
        let law = fig3();
        assert!((law.compression_capacity_j() - (100.0 + 200.0)).abs() < 1e-9);
        assert!((law.tension_capacity_j() - 25.0).abs() < 1e-9);
    }
}
