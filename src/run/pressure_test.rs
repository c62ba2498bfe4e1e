//! The pressure test of a seal (`[pressure_test]`, docs/case-files.md): once the case's
//! fracture volumes are injected, the inlet switches to clean fluid (no more particles) at a
//! pressure that starts at the pressure difference of the sample at the injection's end (the
//! mean since the row before) and rises at `ramp` until the seal fails, as a laboratory
//! plugging test pumps until the plug breaks down. The step that ends the injection is always
//! sampled, so a run that ended there and is resumed with the test switched on
//! (`run --resume DIR --set pressure_test.enabled=true`) is the run that had it from the
//! start.
//!
//! The test reads the seal's hydraulic resistance R = dp / Q_in (pressure difference over
//! inflow, `analysis::sealing::hydraulic_resistance`), averaged over windows of `window`
//! seconds (sums of dp dt and Q_in dt). The first window's R is the test's reference R0. The
//! seal has failed at the first of:
//! - **resistance**: a window's R under `resistance_fraction` times R0 (the seal lets the
//!   fluid through; not the flow alone, which rises with the ramp by Darcy's law while the
//!   seal holds);
//! - **extrusion**: a particle removed past the outlet after the first window (the seal is
//!   pushed out of the fracture);
//! - **cross-section**: no closed cross-section at the samples of at least `window` seconds
//!   (the bridge broke; as `analysis::sealing::seal_losses` reads a broken bridge). During
//!   the test a cross-section counts as closed where particles cover it, moving or not
//!   (`SealingMonitor::covered`): the injection's immobility rule (2 % of the inlet velocity
//!   held for 0.2 ms) reads a seal that compacts under the ramp, creeping a few micrometres
//!   per window, as open. With that rule the quick case "failed" at 1.03 MPa with its
//!   resistance at 1.21 times the start's.
//!
//! The breakdown pressure is the inlet pressure when the failure is seen: at a window's end
//! for the resistance (a resolution of `ramp` x `window`), at the step of the extrusion, and
//! at the first sample of a lasting loss of the cross-section. The test ends without a failure ("held") once the inlet pressure reaches
//! `max_pressure`, and is not run ("no seal") where the last sample before its start has no
//! closed cross-section.
//!
//! The model's walls are rigid and its particles unbreakable: a seal fails only by
//! rearrangement or by extrusion through the outlet, never by crushing particles or opening
//! the fracture. The report says so beside the largest Hertz contact pressure and the
//! paper's rock strength (UCS 120 MPa falling to 86 MPa with temperature).

use crate::analysis::contacts::{largest_overlaps, LargestOverlaps};
use crate::analysis::sealing::hydraulic_resistance;
use crate::case::{Case, PressureTest};
use crate::coupling::{Coupler, StepRecord};
use serde::{Deserialize, Serialize};

/// What the report says beside the contact stress.
pub const NOTE: &str = "rigid walls and unbreakable particles: the seal can fail only by \
rearrangement or by extrusion through the outlet; the paper's rock strength is UCS 120 MPa, \
falling to 86 MPa with temperature";

/// How a test ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// The resistance fell under its fraction of the start's.
    Resistance,
    /// A particle left through the outlet.
    Extrusion,
    /// No closed cross-section at a sample.
    CrossSection,
    /// The inlet pressure reached `max_pressure` with the seal holding.
    Held,
    /// No closed cross-section when the test was to start.
    NoSeal,
}

impl Outcome {
    /// Whether the seal failed (a breakdown pressure exists).
    pub fn failed(&self) -> bool {
        matches!(
            self,
            Outcome::Resistance | Outcome::Extrusion | Outcome::CrossSection
        )
    }
}

/// The outcome as the summary writes it.
pub fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Resistance => "resistance",
        Outcome::Extrusion => "extrusion",
        Outcome::CrossSection => "cross-section",
        Outcome::Held => "held",
        Outcome::NoSeal => "no-seal",
    }
}

/// One averaging window of the test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Window {
    /// End of the window, s.
    pub time_s: f64,
    /// Mean inlet pressure difference, Pa.
    pub pressure_pa: f64,
    /// Mean inflow and outflow, m3/s.
    pub inflow_m3_s: f64,
    pub outflow_m3_s: f64,
    /// Mean pressure over mean inflow, Pa s/m3.
    pub resistance_pa_s_m3: f64,
}

/// The state when the test started.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Start {
    time_s: f64,
    pressure_pa: f64,
    cumulative_loss_m3: f64,
    zone: Option<(f64, f64)>,
}

/// The state when it ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct End {
    time_s: f64,
    pressure_pa: f64,
    outcome: Outcome,
    cumulative_loss_m3: f64,
    /// The sealing zone at the last sample before the end.
    zone: Option<(f64, f64)>,
}

/// A pressure test in progress (part of the run's checkpoint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PressureTestRun {
    settings: PressureTest,
    start: Option<Start>,
    end: Option<End>,
    /// The current window's sums: dt, dp dt, Q_in dt, Q_out dt.
    sums: [f64; 4],
    pub windows: Vec<Window>,
    /// Particles removed at the end of the first window.
    removed_after_first: Option<u64>,
    /// The test started at the last sample; its ramp is switched on after that step.
    start_pending: bool,
    /// The first sample of the current run of samples without a closed cross-section during
    /// the test: its time and inlet pressure.
    open_since: Option<(f64, f64)>,
    /// What run.log should say of the test since the last call: its start, its end.
    #[serde(skip)]
    log: Option<String>,
    /// The last sample's closed slices and zone with a closed cross-section.
    last_closed: usize,
    last_zone: Option<(f64, f64)>,
}

/// What the summary says of the test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PressureTestReport {
    /// "resistance", "extrusion", "cross-section", "held", "no-seal", or "not-started" /
    /// "running" for a run stopped before or during the test.
    pub pressure_test_outcome: String,
    pub breakdown_pressure_pa: Option<f64>,
    pub breakdown_time_s: Option<f64>,
    pub pressure_test_start_time_s: Option<f64>,
    pub pressure_test_start_pressure_pa: Option<f64>,
    pub pressure_test_start_resistance_pa_s_m3: Option<f64>,
    /// The last window's resistance over the first's.
    pub pressure_test_end_resistance_ratio: Option<f64>,
    pub pressure_test_ramp_pa_s: f64,
    /// Fluid out through the outlet during the test, m3.
    pub pressure_test_leaked_volume_m3: Option<f64>,
    /// The sealing zone (from, to; m from the inlet) at the start and at the last sample
    /// before the end.
    pub pressure_test_zone_at_start_m: Option<(f64, f64)>,
    pub pressure_test_zone_at_end_m: Option<(f64, f64)>,
    /// Where it failed: "outlet" for an extrusion, else "sealing zone".
    pub pressure_test_failure_place: Option<&'static str>,
    /// The largest Hertz peak contact pressure at the end, Pa, and the overlaps it is from.
    pub max_contact_stress_pa: f64,
    pub max_overlap_pair_m: f64,
    pub max_overlap_wall_m: f64,
    pub pressure_test_note: &'static str,
}

impl PressureTestRun {
    /// The test of `case`, where it has one.
    pub fn of_case(case: &Case) -> Option<PressureTestRun> {
        let s = &case.pressure_test;
        s.enabled.then(|| PressureTestRun {
            settings: s.clone(),
            start: None,
            end: None,
            sums: [0.0; 4],
            windows: Vec::new(),
            removed_after_first: None,
            start_pending: false,
            log: None,
            open_since: None,
            last_closed: 0,
            last_zone: None,
        })
    }

    /// Whether the test is over (or never ran: no seal).
    pub fn ended(&self) -> bool {
        self.end.is_some()
    }

    fn finish(&mut self, record: &StepRecord, pressure: f64, outcome: Outcome) {
        self.finish_at(record, record.time, pressure, outcome);
    }

    fn finish_at(&mut self, record: &StepRecord, time: f64, pressure: f64, outcome: Outcome) {
        self.log = Some(match outcome {
            Outcome::NoSeal => format!(
                "pressure test: no closed cross-section at the injection's end (t = {:.6e} s): no seal to test",
                record.time
            ),
            Outcome::Held => format!(
                "pressure test: the seal held to {:.6e} Pa (pressure_test.max_pressure) at t = {time:.6e} s",
                pressure
            ),
            o => format!(
                "pressure test: the seal failed ({}) at {pressure:.6e} Pa, t = {time:.6e} s",
                outcome_name(o)
            ),
        });
        self.end = Some(End {
            time_s: time,
            pressure_pa: pressure,
            outcome,
            cumulative_loss_m3: record.cumulative_loss,
            zone: self.last_zone,
        });
    }

    /// After each coupled step of the test: its windows, an extrusion, the end.
    pub fn after_step(&mut self, coupler: &Coupler, record: &StepRecord) {
        if self.ended() || self.start.is_none() || self.start_pending {
            return;
        }
        let dt = coupler.case().time.cfd_step;
        let s = &mut self.sums;
        s[0] += dt;
        s[1] += record.pressure_difference * dt;
        s[2] += record.inlet_flow * dt;
        s[3] += record.outlet_flow * dt;
        if let Some(removed) = self.removed_after_first {
            if record.removed > removed {
                self.finish(record, record.pressure_difference, Outcome::Extrusion);
                return;
            }
        }
        // A window closes on the step that completes it (to a millionth of a step).
        if s[0] < self.settings.window - 1e-6 * dt {
            return;
        }
        let [t, dp, q_in, q_out] = *s;
        self.sums = [0.0; 4];
        let reference = self.windows.first().map_or(q_in / t, |w| w.inflow_m3_s);
        let w = Window {
            time_s: record.time,
            pressure_pa: dp / t,
            inflow_m3_s: q_in / t,
            outflow_m3_s: q_out / t,
            resistance_pa_s_m3: hydraulic_resistance(dp / t, q_in / t, reference),
        };
        self.windows.push(w);
        if self.windows.len() == 1 {
            self.removed_after_first = Some(record.removed);
            return;
        }
        let r0 = self.windows[0].resistance_pa_s_m3;
        let p_now = record.pressure_difference;
        if w.resistance_pa_s_m3 < self.settings.resistance_fraction * r0 {
            self.finish(record, p_now, Outcome::Resistance);
        } else if p_now >= self.settings.max_pressure {
            self.finish(record, p_now, Outcome::Held);
        }
    }

    /// At each sample: the seal's closed slices and zone, and the row's mean pressure
    /// difference. The first sample once the injection is done starts the test from its
    /// pressure ([`PressureTestRun::begin`] then switches the inlet), or finds no seal to
    /// test. During the test, no closed cross-section at the samples of `window` seconds ends
    /// it.
    pub fn after_sample(
        &mut self,
        injection_done: bool,
        record: &StepRecord,
        closed: usize,
        zone: Option<(f64, f64)>,
        mean_pressure_pa: f64,
    ) {
        if self.ended() {
            return;
        }
        if self.start.is_none() {
            (self.last_closed, self.last_zone) = (closed, zone);
            if !injection_done {
                return;
            }
            if closed == 0 || !mean_pressure_pa.is_finite() {
                self.finish(record, f64::NAN, Outcome::NoSeal);
                return;
            }
            self.start = Some(Start {
                time_s: record.time,
                pressure_pa: mean_pressure_pa,
                cumulative_loss_m3: record.cumulative_loss,
                zone,
            });
            self.start_pending = true;
            return;
        }
        if closed > 0 {
            self.open_since = None;
            (self.last_closed, self.last_zone) = (closed, zone);
            return;
        }
        // The zone before the loss stays the failure's place.
        let (t0, p0) = *self
            .open_since
            .get_or_insert((record.time, record.pressure_difference));
        if record.time - t0 >= self.settings.window {
            self.finish_at(record, t0, p0, Outcome::CrossSection);
        }
    }

    /// Switch the coupler's inlet to the test's rising pressure where the test has just
    /// started (after the step's outputs, so that the ramp starts with the next step).
    pub fn begin(&mut self, coupler: &mut Coupler) {
        if let (true, Some(start)) = (std::mem::take(&mut self.start_pending), self.start) {
            coupler.start_pressure_ramp(start.pressure_pa, self.settings.ramp);
            self.log = Some(format!(
                "pressure test: clean fluid from t = {:.6e} s at an inlet pressure rising from {:.6e} Pa at {:e} Pa/s",
                start.time_s, start.pressure_pa, self.settings.ramp
            ));
        }
    }

    /// Whether the test is under way.
    pub fn testing(&self) -> bool {
        self.start.is_some() && !self.ended()
    }

    /// The line run.log should get, once.
    pub fn take_log(&mut self) -> Option<String> {
        self.log.take()
    }

    /// pressure-test.csv (the windows) and pressure-test.svg (pressure and resistance against
    /// time, the failure marked) in the results folder `dir`, once the test started.
    pub fn write_outputs(&self, dir: &std::path::Path) -> anyhow::Result<()> {
        let Some(start) = self.start else {
            return Ok(());
        };
        let mut csv = String::from(
            "time_s,inlet_pressure_pa,inlet_flow_m3_s,outlet_flow_m3_s,resistance_pa_s_m3\n",
        );
        for w in &self.windows {
            csv.push_str(&format!(
                "{:?},{:?},{:?},{:?},{:?}\n",
                w.time_s, w.pressure_pa, w.inflow_m3_s, w.outflow_m3_s, w.resistance_pa_s_m3
            ));
        }
        crate::io::write_atomic(&dir.join("pressure-test.csv"), csv.as_bytes())?;
        let windows: Vec<crate::analysis::plots::TestWindow> = self
            .windows
            .iter()
            .map(|w| crate::analysis::plots::TestWindow {
                time_s: w.time_s,
                pressure_pa: w.pressure_pa,
                resistance_pa_s_m3: w.resistance_pa_s_m3,
            })
            .collect();
        let failed = self.end.filter(|e| e.outcome.failed());
        let what = failed.map(|e| outcome_name(e.outcome));
        let title = format!(
            "pressure test: {} Pa/s from {:.3} MPa\n{}",
            crate::analysis::style::short_number(self.settings.ramp),
            1e-6 * start.pressure_pa,
            match self.end {
                Some(e) if e.outcome.failed() => format!(
                    "failed ({}) at {:.3} MPa, {:.3} ms after the start",
                    outcome_name(e.outcome),
                    1e-6 * e.pressure_pa,
                    1e3 * (e.time_s - start.time_s)
                ),
                Some(e) => format!("held to {:.3} MPa", 1e-6 * e.pressure_pa),
                None => "still running".to_string(),
            }
        );
        crate::analysis::plots::pressure_test(
            &dir.join("pressure-test.svg"),
            &windows,
            start.time_s,
            self.settings.resistance_fraction,
            failed.zip(what).map(|(e, w)| (e.time_s, e.pressure_pa, w)),
            &title,
        )
    }

    /// The summary's report, with the contact stress of the particles at the end.
    pub fn report(&self, coupler: &Coupler) -> PressureTestReport {
        let case = coupler.case();
        let state = coupler.state();
        let overlaps: LargestOverlaps = largest_overlaps(&state.particles, &case.fracture);
        let p = &case.particles;
        let outcome = match (self.start, self.end) {
            (_, Some(e)) => outcome_name(e.outcome).to_string(),
            (Some(_), None) => "running".to_string(),
            (None, None) => "not-started".to_string(),
        };
        let failed = self.end.filter(|e| e.outcome.failed());
        PressureTestReport {
            pressure_test_outcome: outcome,
            breakdown_pressure_pa: failed.map(|e| e.pressure_pa),
            breakdown_time_s: failed.map(|e| e.time_s),
            pressure_test_start_time_s: self.start.map(|s| s.time_s),
            pressure_test_start_pressure_pa: self.start.map(|s| s.pressure_pa),
            pressure_test_start_resistance_pa_s_m3: self
                .windows
                .first()
                .map(|w| w.resistance_pa_s_m3),
            pressure_test_end_resistance_ratio: match (self.windows.first(), self.windows.last()) {
                (Some(a), Some(b)) if self.windows.len() > 1 => {
                    Some(b.resistance_pa_s_m3 / a.resistance_pa_s_m3)
                }
                _ => None,
            },
            pressure_test_ramp_pa_s: self.settings.ramp,
            pressure_test_leaked_volume_m3: self.start.map(|s| {
                let loss = self.end.map_or(coupler.last_record().cumulative_loss, |e| {
                    e.cumulative_loss_m3
                });
                loss - s.cumulative_loss_m3
            }),
            pressure_test_zone_at_start_m: self.start.and_then(|s| s.zone),
            pressure_test_zone_at_end_m: self.end.and_then(|e| e.zone),
            pressure_test_failure_place: failed.map(|e| match e.outcome {
                Outcome::Extrusion => "outlet",
                _ => "sealing zone",
            }),
            max_contact_stress_pa: overlaps
                .peak_contact_pressure(p.youngs_modulus, p.poisson_ratio),
            max_overlap_pair_m: overlaps.pair,
            max_overlap_wall_m: overlaps.wall,
            pressure_test_note: NOTE,
        }
    }
}
