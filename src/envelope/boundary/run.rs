//! A sweep's landings: its corners checked, the scan and bisection per x
//! value, or the adaptive design over the square.

use super::plan::min_max;
use super::*;

impl Sweep {
    /// Every corner of the sweep (ends of x and y, every series value) must
    /// give a valid model.
    pub(super) fn check_corners(&self, path: &str) -> ConfigResult<()> {
        let xs = [self.x.1[0], self.x.1[self.x.1.len() - 1]];
        let ss: Vec<Option<f64>> = match &self.series {
            Some((_, v)) => v.iter().map(|s| Some(*s)).collect(),
            None => vec![None],
        };
        for xv in xs {
            for yv in [self.y.1, self.y.2] {
                for sv in &ss {
                    self.model(xv, yv, *sv).map_err(|e| {
                        ConfigError::new(
                            path,
                            format!(
                                "at {} = {xv}, {} = {yv}: `{}`: {}",
                                self.x.0, self.y.0, e.key, e.message
                            ),
                        )
                    })?;
                }
            }
        }
        Ok(())
    }

    /// The model of one sweep point.
    pub fn model(&self, x: f64, y: f64, series: Option<f64>) -> ConfigResult<crate::Model> {
        let mut set = vec![(0, x), (1, y)];
        if let Some(s) = series {
            set.push((2, s));
        }
        self.builder.model_with(&set)
    }

    /// Land `model` and judge it: `None` for a numerical failure judged
    /// on one mode (no verdict); an interrupted landing stops the sweep
    /// ([`crate::Error::Interrupted`]).
    fn judge(&self, model: &crate::Model) -> crate::Result<Option<bool>> {
        let r = simulate(model, None);
        if r.interrupted {
            return Err(crate::Error::Interrupted);
        }
        Ok(self.criterion.verdict(&r))
    }

    /// Landings of the whole sweep at most: per point the scan plus the
    /// bisection of one scan interval, `(n − 1)` intervals down to the
    /// tolerance, i.e. `⌈log2(1 / ((n − 1) tol))⌉` halvings.
    pub fn landings(&self) -> u64 {
        let curves = self.series.as_ref().map_or(1, |s| s.1.len()) as u64;
        if let Method::Adaptive { budget, .. } = &self.method {
            return curves * *budget as u64;
        }
        let points = self.x.1.len() * self.series.as_ref().map_or(1, |s| s.1.len());
        let interval = 1.0 / (self.scan_points.max(2) - 1) as f64;
        let halvings = (interval / self.tolerance).log2().ceil().max(0.0) as u64;
        points as u64 * (self.scan_points as u64 + halvings)
    }

    /// One curve point: [`search`] of this sweep's y range at `x`.
    pub fn point(&self, x: f64, series: Option<f64>) -> crate::Result<Point> {
        let mut landings = 0u64;
        let fails_at = |y: f64| -> crate::Result<Option<bool>> {
            landings += 1;
            let model = self.model(x, y, series)?;
            self.judge(&model)
        };
        let b = search(
            (self.y.1, self.y.2),
            self.scan_points,
            self.tolerance,
            fails_at,
        )?;
        Ok(Point {
            method: PointMethod::Sweep,
            level: f64::NAN,
            boundary: self.name.clone(),
            series: self.series.as_ref().map_or(String::new(), |s| s.0.clone()),
            series_value: series.unwrap_or(f64::NAN),
            x: self.x.0.clone(),
            x_value: x,
            y: self.y.0.clone(),
            y_critical: b.critical,
            y_safe: b.safe,
            y_fail: b.fail,
            y_lowest_fail: b.lowest_fail,
            y_highest_safe: b.highest_safe,
            landings,
            non_monotonic: b.non_monotonic,
            fails_at_min: b.fails_at_min,
            safe_at_max: b.safe_at_max,
            numerical_failures: b.numerical_failures,
            near_numerical_failure: b.near_numerical_failure,
            criterion: self.criterion,
        })
    }

    /// The adaptive design of one curve (series value), each round's
    /// landings in parallel; its rows per level and x value.
    fn adaptive(&self, series: Option<f64>) -> crate::Result<Vec<Point>> {
        let Method::Adaptive {
            initial,
            budget,
            batch,
            levels,
            dispersed,
        } = &self.method
        else {
            unreachable!("adaptive() of a sweep");
        };
        let (x0, x1) = min_max(&self.x.1);
        let (y0, y1) = (self.y.1, self.y.2);
        let xs: Vec<f64> = self.x.1.iter().map(|x| (x - x0) / (x1 - x0)).collect();
        let settings = crate::stats::adaptive::Settings {
            initial: *initial,
            budget: *budget,
            batch: *batch,
            tolerance: self.tolerance,
            levels: levels.clone(),
            seed: 0,
            noisy: *dispersed,
        };
        let others = if *dispersed {
            Some(Others::new(&self.plan, &self.keys, *budget, &self.name)?)
        } else {
            None
        };
        // Design landing `i` is campaign case `i` for the other inputs.
        let mut landed = 0u64;
        let found = crate::stats::adaptive::run(&settings, &xs, |pts| {
            let first = landed;
            landed += pts.len() as u64;
            pts.par_iter()
                .enumerate()
                .map(|(k, z)| {
                    let (xv, yv) = (x0 + z[0] * (x1 - x0), y0 + z[1] * (y1 - y0));
                    let model = match &others {
                        None => self.model(xv, yv, series)?,
                        Some(o) => {
                            let mut set = vec![(0, xv), (1, yv)];
                            set.extend(series.map(|s| (2, s)));
                            o.model(first + k as u64, &set)?
                        }
                    };
                    self.judge(&model)
                })
                .collect::<crate::Result<Vec<Option<bool>>>>()
        })?;
        // Each landing counted on its nearest column.
        let nearest = |z: [f64; 2], column: Option<usize>| {
            column.unwrap_or_else(|| {
                (0..xs.len())
                    .min_by(|a, b| (xs[*a] - z[0]).abs().total_cmp(&(xs[*b] - z[0]).abs()))
                    .unwrap_or(0)
            })
        };
        let mut per_column = vec![0u64; xs.len()];
        let mut undecided = vec![0u64; xs.len()];
        for l in &found.design {
            per_column[nearest(l.z, l.column)] += 1;
        }
        for &(z, column) in &found.undecided {
            per_column[nearest(z, column)] += 1;
            undecided[nearest(z, column)] += 1;
        }
        let y = |v: f64| y0 + v * (y1 - y0);
        let mut out = Vec::new();
        for (k, (level, crossings)) in found.contours.iter().enumerate() {
            for (j, c) in crossings.iter().enumerate() {
                out.push(Point {
                    method: PointMethod::Adaptive,
                    level: *level,
                    boundary: self.name.clone(),
                    series: self.series.as_ref().map_or(String::new(), |s| s.0.clone()),
                    series_value: series.unwrap_or(f64::NAN),
                    x: self.x.0.clone(),
                    x_value: self.x.1[j],
                    y: self.y.0.clone(),
                    y_critical: y(c.critical),
                    y_safe: y(c.lower),
                    y_fail: y(c.upper),
                    y_lowest_fail: y(c.upper),
                    y_highest_safe: y(c.lower),
                    landings: if k == 0 { per_column[j] } else { 0 },
                    non_monotonic: c.non_monotonic,
                    fails_at_min: c.fails_at_min,
                    safe_at_max: c.safe_at_max,
                    numerical_failures: if k == 0 { undecided[j] } else { 0 },
                    near_numerical_failure: false,
                    criterion: self.criterion,
                });
            }
        }
        Ok(out)
    }

    /// Every point of the sweep, in parallel.
    pub fn run(&self) -> crate::Result<Vec<Point>> {
        let series: Vec<Option<f64>> = match &self.series {
            Some((_, v)) => v.iter().map(|s| Some(*s)).collect(),
            None => vec![None],
        };
        if matches!(self.method, Method::Adaptive { .. }) {
            let mut out = Vec::new();
            for s in series {
                out.extend(self.adaptive(s)?);
            }
            return Ok(out);
        }
        let jobs: Vec<(Option<f64>, f64)> = series
            .iter()
            .flat_map(|s| self.x.1.iter().map(move |x| (*s, *x)))
            .collect();
        jobs.par_iter().map(|(s, x)| self.point(*x, *s)).collect()
    }
}
