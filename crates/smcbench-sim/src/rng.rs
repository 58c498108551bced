//! Seeded random streams. Every stream of a run derives from the run's seed and a stream id
//! through SplitMix64 mixing, then feeds a Xoshiro256++ generator (a named, stable PRNG: the
//! same seed gives the same numbers on every platform and version of this crate). The plant's
//! transcendental functions come from the pure-Rust `libm`, not the system C library, so a
//! run does not change with the platform's libm either.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The PRNG used for every stream.
pub type Rng = Xoshiro256PlusPlus;

/// Stream ids: one per random source, so adding a source never shifts another's numbers.
#[derive(Clone, Copy, Debug)]
#[repr(u64)]
pub enum Stream {
    /// Sensor noise n_k.
    SensorNoise = 1,
    /// The band-limited random force.
    RandomForce = 2,
}

/// SplitMix64 finalizer: a bijective mix of 64 bits.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of `stream` for a run with `seed`.
pub fn stream(seed: u64, stream: Stream) -> Rng {
    Rng::seed_from_u64(mix(seed ^ mix(stream as u64)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngCore;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<u64> = (0..4)
            .map({
                let mut r = stream(1, Stream::SensorNoise);
                move |_| r.next_u64()
            })
            .collect();
        let b: Vec<u64> = (0..4)
            .map({
                let mut r = stream(1, Stream::SensorNoise);
                move |_| r.next_u64()
            })
            .collect();
        let c: Vec<u64> = (0..4)
            .map({
                let mut r = stream(1, Stream::RandomForce);
                move |_| r.next_u64()
            })
            .collect();
        let d: Vec<u64> = (0..4)
            .map({
                let mut r = stream(2, Stream::SensorNoise);
                move |_| r.next_u64()
            })
            .collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(a, d);
    }

    /// The first number of the sensor-noise stream of seed 1.
    const PINNED: u64 = 0xc68b_b811_f588_f93f;

    #[test]
    fn pinned_first_value() {
        // A changed PRNG or derivation would silently change every golden result: pin it.
        let v = stream(1, Stream::SensorNoise).next_u64();
        assert_eq!(v, PINNED);
        // SplitMix64's published first output for state 0
        assert_eq!(mix(0), 0xE220_A839_7B1D_CDAF);
    }
}
