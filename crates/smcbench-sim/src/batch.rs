//! The batched engine: L runs of one engine (different seeds) advance in lock-step, the plant
//! states as structure of arrays in SIMD lanes.
//!
//! Per sample, each lane's sensor (its own noise stream), controller and random force run as
//! in a single run (scalar, on that lane's data); then one call adds the sample of all L lanes
//! to their metrics ([`LaneAccumulator::push`]) and integrates the L plants over the period
//! with [`Plant::step_lanes`]. That call is dispatched at run time to the widest instruction set the processor has
//! (AVX-512: 8 lanes of `f64` per instruction; AVX2, SSE2, NEON, or the portable code
//! elsewhere, e.g. on `wasm32`), through `pulp`, which keeps this crate free of `unsafe`.
//!
//! Every lane computes exactly the operations of [`Engine::run`] on its own data (see
//! [`crate::lanes`] and [`crate::kernels`]), so a run's metrics are bit for bit the same
//! alone, in a batch, on any lane, at any instruction-set level. A lane whose state goes
//! non-finite stops as a single run does (the same `diverged_at` and metrics); the others go
//! on.

use pulp::{Arch, Simd, WithSimd};
use smcbench_core::{Controller, Step};

use crate::engine::Engine;
use crate::metrics::{Inputs, LaneAccumulator, Metrics};
use crate::plant::Plant;
use crate::sensor::{RandomForce, Sensor};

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

struct StepOp<'a, const L: usize> {
    plant: &'a Plant,
    acc: &'a mut LaneAccumulator<L>,
    k: u64,
    sample: &'a Inputs<L>,
    x: &'a mut [f64; L],
    xdot: &'a mut [f64; L],
    v: &'a mut [f64; L],
    u: &'a [f64; L],
    fr: &'a [f64; L],
}

impl<const L: usize> WithSimd for StepOp<'_, L> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) {
        // `Arch::dispatch` calls this inside a function compiled with the level's target
        // features; inlined there, the element loops of the step become its vector
        // instructions
        self.acc.push(self.k, self.sample);
        self.plant
            .step_lanes(self.x, self.xdot, self.v, self.u, self.fr)
    }
}

impl<C: Controller + Clone> Engine<C> {
    /// The metrics of one run per seed, in the order of `seeds`: element i is bit for bit
    /// `self.run(seeds[i], &mut ())`. The runs go through the batched engine in groups of
    /// [`LANES`] (a last group of 5–8 in 8 lanes, of 2–4 in 4, a single one alone); no trace
    /// is kept.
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
        if self.builtin().is_none() {
            return seeds.iter().map(|&s| self.run(s, &mut ())).collect();
        }
        let arch = Arch::new();
        let mut out = Vec::with_capacity(seeds.len());
        for chunk in seeds.chunks(LANES) {
            match chunk.len() {
                9.. => self.run_lanes::<16>(plant, arch, chunk, &mut out),
                5.. => self.run_lanes::<8>(plant, arch, chunk, &mut out),
                2.. => self.run_lanes::<4>(plant, arch, chunk, &mut out),
                _ => out.extend(chunk.iter().map(|&s| self.run(s, &mut ()))),
            }
        }
        out
    }

    /// Up to L runs in L lanes (unused lanes idle), in the precision of the controller.
    fn run_lanes<const L: usize>(
        &self,
        plant: &Plant,
        arch: Arch,
        seeds: &[u64],
        out: &mut Vec<Metrics>,
    ) {
        match self.control32 {
            // the measured error rounded to f32 once, the outputs widened exactly (as `run`)
            Some(c32) => self.lanes_with::<L, _>(
                plant,
                arch,
                seeds,
                out,
                || {
                    let mut c = c32;
                    c.reset();
                    c
                },
                |c, e| c.update(e as f32).cast::<f64>(),
            ),
            None => self.lanes_with::<L, _>(
                plant,
                arch,
                seeds,
                out,
                || {
                    let mut c = self.control.clone();
                    c.reset();
                    c
                },
                |c, e| c.update(e),
            ),
        }
    }

    #[inline(always)]
    fn lanes_with<const L: usize, K>(
        &self,
        plant: &Plant,
        arch: Arch,
        seeds: &[u64],
        out: &mut Vec<Metrics>,
        fresh: impl Fn() -> K,
        update: impl Fn(&mut K, f64) -> Step,
    ) {
        let s = &self.scenario;
        let seeds = &seeds[..seeds.len().min(L)];
        let n = s.samples();
        let rate = s.sensor.rate;
        let x_r = s.reference;
        let u_gr = self.nominal().feedforward;
        let band = s.metrics.band * s.step_size();
        // each lane's own scalar parts, side by side; the metrics of all lanes in one
        // structure of arrays (their accumulation branch-free across the lanes)
        struct Lane<K> {
            control: K,
            sensor: Sensor,
            random: RandomForce,
        }
        let mut lanes: Vec<Lane<K>> = seeds
            .iter()
            .map(|&q| Lane {
                control: fresh(),
                sensor: Sensor::new(s, q),
                random: RandomForce::new(s, q),
            })
            .collect();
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
            live: std::array::from_fn(|i| i < lanes.len()),
        };
        for k in 0..n {
            let mut any = false;
            for (i, lane) in lanes.iter_mut().enumerate() {
                if !sample.live[i] {
                    continue;
                }
                if !(x[i].is_finite() && xdot[i].is_finite() && v[i].is_finite()) {
                    acc.diverge(i, k);
                    sample.live[i] = false;
                    // an idle lane integrates a harmless state
                    (x[i], xdot[i], v[i], u[i], fr[i]) = (y0.x, y0.xdot, y0.v, 0.0, 0.0);
                    continue;
                }
                any = true;
                let x_meas = lane.sensor.measure(x[i]);
                let step = update(&mut lane.control, x_meas - x_r);
                u[i] = step.u_sm + u_gr;
                sample.x_meas[i] = x_meas;
                sample.u_sm[i] = step.u_sm;
                sample.updated[i] = step.sigma_m_updated;
                sample.valid[i] = step.valid;
                fr[i] = lane.random.next_force();
            }
            if !any {
                break;
            }
            sample.x = x;
            sample.xdot = xdot;
            sample.u = u;
            arch.dispatch(StepOp {
                plant,
                acc: &mut acc,
                k,
                sample: &sample,
                x: &mut x,
                xdot: &mut xdot,
                v: &mut v,
                u: &u,
                fr: &fr,
            });
        }
        out.extend(acc.finish(rate).into_iter().take(lanes.len()));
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
