//! The batched engine: L runs of one engine (different seeds) advance in lock-step, their
//! states as structure of arrays in SIMD lanes.
//!
//! Per sample, each lane's divergence check and random force run on that lane alone (scalar);
//! then one call, dispatched at run time to the widest instruction set the processor has
//! (AVX-512: 8 lanes of `f64` per instruction; AVX2, SSE2, NEON, or the portable code
//! elsewhere, e.g. on `wasm32`, through `pulp`, which keeps this crate free of `unsafe`), does
//! the rest for all L lanes: the sensors ([`SensorLanes`]), the built-in control loop as one
//! [`Pack`] of L runs (`smcbench_core::Lanes`), the metrics ([`LaneAccumulator::push`]) and
//! the plants ([`Plant::step_lanes`]). The chattering spectra at the end are computed for all
//! lanes together as well ([`crate::metrics::spectral_peaks`]).
//!
//! Every lane computes exactly the operations of [`Engine::run`] on its own data (see
//! [`crate::lanes`] and [`crate::kernels`]), so a run's metrics are bit for bit the same
//! alone, in a batch, on any lane, at any instruction-set level. A lane whose state goes
//! non-finite stops as a single run does (the same `diverged_at` and metrics); the others go
//! on.

use pulp::{Arch, Simd, WithSimd};
use smcbench_core::{controller, AnyController, ControlLoop, Controller, Pack};

use crate::engine::Engine;
use crate::metrics::{Inputs, LaneAccumulator, Metrics};
use crate::plant::Plant;
use crate::sensor::{RandomForce, SensorLanes};

/// Runs per batch: two AVX-512 registers of 8 `f64` lanes (four AVX2 ones). Two vectors per
/// batch beat one by about 5 % on an AVX-512 machine: the scalar per-lane work of one half
/// overlaps the other's latency.
pub const LANES: usize = 16;

/// Runs per group for `runs` runs spread over `threads` workers: [`LANES`] when every worker
/// gets a full group, else half of it (one AVX-512 vector), so that a small batch still keeps
/// every thread busy.
pub fn group_size(runs: usize, threads: usize) -> usize {
    if runs >= LANES * threads.max(1) {
        LANES
    } else {
        LANES / 2
    }
}

/// The instruction set the batched plant step dispatches to on this machine, e.g.
/// `"x86-64-v4 (AVX-512)"`.
pub fn instruction_set() -> &'static str {
    // `Arch` is an enum of the levels pulp detected
    let name = format!("{:?}", Arch::new());
    if name.starts_with("V4") {
        "x86-64-v4 (AVX-512)"
    } else if name.starts_with("V3") {
        "x86-64-v3 (AVX2)"
    } else if name.starts_with("Neon") {
        "aarch64 NEON"
    } else if name.starts_with("Simd128") {
        "wasm32 simd128"
    } else {
        "portable"
    }
}

/// SIMD lanes of `f64` the dispatched plant step uses per instruction on this machine.
pub fn simd_width() -> usize {
    match instruction_set() {
        "x86-64-v4 (AVX-512)" => 8,
        "x86-64-v3 (AVX2)" => 4,
        "portable" => 1,
        _ => 2,
    }
}

/// What one lane-step of the controllers gives: u_sm, σ_M updated, valid, lane by lane.
type Control<const L: usize> = ([f64; L], [bool; L], [bool; L]);

/// The built-in controller's loop as a pack of L runs, in either precision: lane i's error in,
/// lane i's u_sm, σ_M update and validity out.
trait LaneLoop<const L: usize> {
    fn step(&mut self, e: [f64; L]) -> Control<L>;
}

impl<const L: usize> LaneLoop<L>
    for controller::ControlLoop<controller::AnyController<Pack<f64, L>>, Pack<f64, L>>
{
    #[inline(always)]
    fn step(&mut self, e: [f64; L]) -> Control<L> {
        let step = self.update(Pack(e));
        (step.u_sm.0, step.sigma_m_updated.0, step.valid.0)
    }
}

/// The single-precision loop: the measured error rounded to f32 once, the outputs widened
/// exactly (as `run` does).
impl<const L: usize> LaneLoop<L>
    for controller::ControlLoop<controller::AnyController<Pack<f32, L>>, Pack<f32, L>>
{
    #[inline(always)]
    fn step(&mut self, e: [f64; L]) -> Control<L> {
        let step = self.update(Pack(e.map(|v| v as f32)));
        (
            step.u_sm.0.map(f64::from),
            step.sigma_m_updated.0,
            step.valid.0,
        )
    }
}

struct StepOp<'a, K, const L: usize> {
    plant: &'a Plant,
    sensors: &'a mut SensorLanes<L>,
    control: &'a mut K,
    x_r: f64,
    u_gr: f64,
    acc: &'a mut LaneAccumulator<L>,
    k: u64,
    sample: &'a mut Inputs<L>,
    x: &'a mut [f64; L],
    xdot: &'a mut [f64; L],
    v: &'a mut [f64; L],
    u: &'a mut [f64; L],
    fr: &'a [f64; L],
}

impl<K: LaneLoop<L>, const L: usize> WithSimd for StepOp<'_, K, L> {
    type Output = ();
    #[inline(always)]
    #[allow(clippy::needless_range_loop)] // lane loops index their arrays (see crate::lanes)
    fn with_simd<S: Simd>(self, _simd: S) {
        // `Arch::dispatch` calls this inside a function compiled with the level's target
        // features; inlined there, the element loops of the controllers, the metrics and the
        // plant become its vector instructions
        let sample = self.sample;
        sample.x_meas = self.sensors.measure(*self.x);
        let e = sample.x_meas.map(|m| m - self.x_r);
        let (u_sm, updated, valid) = self.control.step(e);
        for i in 0..L {
            // a stopped lane integrates a harmless state without input
            self.u[i] = if sample.live[i] {
                u_sm[i] + self.u_gr
            } else {
                0.0
            };
        }
        sample.u_sm = u_sm;
        sample.updated = updated;
        sample.valid = valid;
        sample.x = *self.x;
        sample.xdot = *self.xdot;
        sample.u = *self.u;
        self.acc.push(self.k, sample);
        self.plant
            .step_lanes(self.x, self.xdot, self.v, self.u, self.fr)
    }
}

impl<C: Controller + Clone + 'static> Engine<C> {
    /// The metrics of one run per seed, in the order of `seeds`: element i is bit for bit
    /// `self.run(seeds[i], &mut ())`. The runs go through the batched engine in groups of
    /// [`LANES`] (a last group of 9–16 in 16 lanes, of 5–8 in 8, of 2–4 in 4, a single one
    /// alone); no trace is kept.
    /// Sequential: parallelize over groups of seeds (e.g. `par_chunks(LANES)`).
    ///
    /// A custom controller ([`Engine::custom`]) runs one seed after the other instead
    /// (1 lane): its copies may share state (a Python object, an `Arc`), which interleaved
    /// runs would mix.
    pub fn run_many(&self, seeds: &[u64]) -> Vec<Metrics> {
        let crate::plants::Model::VoiceCoil(plant) = &self.plant else {
            // an ODE plant (a built-in second plant, a user plant): one run at a time
            return seeds.iter().map(|&s| self.run(s, &mut ())).collect();
        };
        // a built-in kind's loop (`C` is then `AnyController`)
        let builtin =
            (&self.control as &dyn std::any::Any).downcast_ref::<ControlLoop<AnyController>>();
        let (Some(control), Some(_)) = (builtin, self.builtin()) else {
            return seeds.iter().map(|&s| self.run(s, &mut ())).collect();
        };
        let arch = Arch::new();
        let mut out = Vec::with_capacity(seeds.len());
        for chunk in seeds.chunks(LANES) {
            match chunk.len() {
                9.. => self.run_lanes::<16>(plant, control, arch, chunk, &mut out),
                5.. => self.run_lanes::<8>(plant, control, arch, chunk, &mut out),
                2.. => self.run_lanes::<4>(plant, control, arch, chunk, &mut out),
                _ => out.extend(chunk.iter().map(|&s| self.run(s, &mut ()))),
            }
        }
        out
    }

    /// Up to L runs in L lanes (unused lanes idle), in the precision of the controller: the
    /// built-in controller's loop as a [`Pack`] of L runs.
    fn run_lanes<const L: usize>(
        &self,
        plant: &Plant,
        control: &ControlLoop<AnyController>,
        arch: Arch,
        seeds: &[u64],
        out: &mut Vec<Metrics>,
    ) {
        match self.control32 {
            Some(c32) => {
                let mut c = c32;
                c.reset();
                self.lanes_with::<L, _>(plant, arch, seeds, out, c.lanes::<L>())
            }
            None => {
                let mut c = *control;
                c.reset();
                self.lanes_with::<L, _>(plant, arch, seeds, out, c.lanes::<L>())
            }
        }
    }

    #[inline(always)]
    fn lanes_with<const L: usize, K: LaneLoop<L>>(
        &self,
        plant: &Plant,
        arch: Arch,
        seeds: &[u64],
        out: &mut Vec<Metrics>,
        mut control: K,
    ) {
        let s = &self.scenario;
        let seeds = &seeds[..seeds.len().min(L)];
        let n = s.samples();
        let rate = s.sensor.rate;
        let x_r = s.reference;
        let u_gr = self.nominal().feedforward;
        let band = s.metrics.band * s.step_size();
        // each lane's own noise streams, side by side: the sensors and the controllers of all
        // lanes as lane vectors, the metrics of all lanes in one structure of arrays
        let mut sensors = SensorLanes::<L>::new(s, seeds);
        let mut random: Vec<RandomForce> = seeds.iter().map(|&q| RandomForce::new(s, q)).collect();
        let mut acc = LaneAccumulator::<L>::new(
            n,
            rate,
            x_r,
            band,
            s.metrics.steady_from,
            s.metrics.chatter_min_freq,
        );
        let y0 = Plant::initial_state(s);
        let (mut x, mut xdot, mut v) = ([y0.x; L], [y0.xdot; L], [y0.v; L]);
        let (mut u, mut fr) = ([0.0; L], [0.0; L]);
        let mut sample = Inputs {
            x: [0.0; L],
            xdot: [0.0; L],
            x_meas: [0.0; L],
            u_sm: [0.0; L],
            u: [0.0; L],
            updated: [false; L],
            valid: [true; L],
            // the lanes beyond the seeds never run
            live: std::array::from_fn(|i| i < random.len()),
        };
        for k in 0..n {
            let mut any = false;
            for (i, random) in random.iter_mut().enumerate() {
                if !sample.live[i] {
                    continue;
                }
                if !(x[i].is_finite() && xdot[i].is_finite() && v[i].is_finite()) {
                    acc.diverge(i, k);
                    sample.live[i] = false;
                    // a stopped lane integrates a harmless state
                    (x[i], xdot[i], v[i], fr[i]) = (y0.x, y0.xdot, y0.v, 0.0);
                    continue;
                }
                any = true;
                fr[i] = random.next_force();
            }
            if !any {
                break;
            }
            arch.dispatch(StepOp {
                plant,
                sensors: &mut sensors,
                control: &mut control,
                x_r,
                u_gr,
                acc: &mut acc,
                k,
                sample: &mut sample,
                x: &mut x,
                xdot: &mut xdot,
                v: &mut v,
                u: &mut u,
                fr: &fr,
            });
        }
        out.extend(acc.finish(rate).into_iter().take(random.len()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_group_is_full_only_when_every_thread_gets_one() {
        assert_eq!(group_size(32, 2), LANES);
        assert_eq!(group_size(16, 1), LANES);
        // 16 seeds on 2 threads: two groups of 8, one per thread
        assert_eq!(group_size(16, 2), LANES / 2);
        assert_eq!(group_size(3, 4), LANES / 2);
        assert_eq!(group_size(100, 0), LANES);
    }
}
