//! The traces the page plots, decimated in the engine's observer so that a run of any
//! length gives a few thousand points: min/max envelopes over fixed time buckets (the
//! chattering stays visible), the steady-state window, the last samples as they are, and
//! the phase plane.

use serde::Serialize;
use smcbench_sim::{Observer, Sample, ValidScenario};

/// Buckets of each envelope.
pub const TRACE_BUCKETS: usize = 700;

/// Samples kept as they are at the end of the run (the switching pattern of u_sm).
pub const TAIL: usize = 300;

/// Points of the phase plane.
pub const PHASE_POINTS: u64 = 2500;

/// A min/max envelope over equal time buckets of `[t0, t1]`.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Envelope {
    /// Start of the window \[s\].
    pub t0: f64,
    /// End of the window \[s\].
    pub t1: f64,
    /// Smallest value of each bucket (`null` where empty or not finite).
    pub min: Vec<Option<f32>>,
    /// Largest value of each bucket.
    pub max: Vec<Option<f32>>,
}

impl Envelope {
    fn new(t0: f64, t1: f64) -> Self {
        Self {
            t0,
            t1,
            min: vec![None; TRACE_BUCKETS],
            max: vec![None; TRACE_BUCKETS],
        }
    }

    fn add(&mut self, t: f64, v: f64) {
        if !(t >= self.t0 && t <= self.t1 && v.is_finite()) {
            return;
        }
        let span = self.t1 - self.t0;
        let b = if span > 0.0 {
            (((t - self.t0) / span) * TRACE_BUCKETS as f64) as usize
        } else {
            0
        };
        let b = b.min(TRACE_BUCKETS - 1);
        let v = v as f32;
        self.min[b] = Some(self.min[b].map_or(v, |m| m.min(v)));
        self.max[b] = Some(self.max[b].map_or(v, |m| m.max(v)));
    }
}

/// The observer that records the page's traces.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Trace {
    /// Reference x_r \[m\].
    pub reference: f64,
    /// x(t) over the run \[m\].
    pub x: Envelope,
    /// x(t) − x_r over the steady-state window \[m\].
    pub zoom: Envelope,
    /// u_sm(t) over the run \[V\].
    pub u_sm: Envelope,
    /// E(t) over the run (each bucket's min and max) \[V·s\].
    pub energy: Envelope,
    /// The last samples: t \[s\].
    pub tail_t: Vec<f64>,
    /// x − x_r \[m\] of the last samples.
    pub tail_e: Vec<f32>,
    /// u_sm \[V\] of the last samples.
    pub tail_u: Vec<f32>,
    /// Phase plane: x − x_r \[m\].
    pub phase_e: Vec<Option<f32>>,
    /// Phase plane: ẋ \[m/s\].
    pub phase_v: Vec<Option<f32>>,
    #[serde(skip)]
    stride: u64,
    #[serde(skip)]
    n: u64,
}

impl Trace {
    /// An empty trace for a run of `s`.
    pub fn new(s: &ValidScenario) -> Self {
        let n = s.samples();
        let t1 = n as f64 / s.sensor.rate;
        Self {
            reference: s.reference,
            x: Envelope::new(0.0, t1),
            zoom: Envelope::new(s.metrics.steady_from.min(t1), t1),
            u_sm: Envelope::new(0.0, t1),
            energy: Envelope::new(0.0, t1),
            stride: (n / PHASE_POINTS).max(1),
            n,
            ..Default::default()
        }
    }
}

fn finite(v: f64) -> Option<f32> {
    v.is_finite().then_some(v as f32)
}

impl Observer for Trace {
    fn sample(&mut self, s: &Sample) {
        let e = s.x - self.reference;
        self.x.add(s.t, s.x);
        self.zoom.add(s.t, e);
        self.u_sm.add(s.t, s.u_sm);
        self.energy.add(s.t, s.energy);
        if s.k + TAIL as u64 >= self.n {
            self.tail_t.push(s.t);
            self.tail_e.push(e as f32);
            self.tail_u.push(s.u_sm as f32);
        }
        if s.k.is_multiple_of(self.stride) {
            self.phase_e.push(finite(e));
            self.phase_v.push(finite(s.xdot));
        }
    }
}
