//! The byte protocol of processor-in-the-loop runs (`smcbench pil`, docs/pil.md): the host
//! simulates the plant, sensor and noise; the target (a firmware on the board or in an
//! emulator) runs the single-precision loop, `smc_loop_init_f32` once and
//! `smc_loop_update_f32` per sample, over a byte link (a UART).
//!
//! Every frame is a one-byte tag and a fixed payload, little-endian:
//!
//! | tag | direction | payload |
//! |---|---|---|
//! | `SMC_PIL_HELLO` | target → host, at boot | `"SMCP"`, the version (1 byte), the instructions and the timer ticks of a calibration loop (u32, u32) |
//! | `SMC_PIL_PARAMS` | host → target | the length (u16, `SMC_PIL_PARAMS_BYTES`), an `SmcParams` in its C layout |
//! | `SMC_PIL_READY` | target → host | `smc_loop_init_f32`'s result (i32) |
//! | `SMC_PIL_ERROR` | host → target | the measured error e = x_meas − x_ref (f32) |
//! | `SMC_PIL_STEP` | target → host | the `SmcStepF32` (28 bytes), the timer ticks of the update (u32) |
//! | `SMC_PIL_QUIT` | host → target | none: the target stops |
//!
//! The layouts are those of the C header (`SmcParams` with its one padding word after
//! `stall_window`, zero on the wire; `SmcStepF32` without padding): a C firmware moves them
//! with `memcpy`, a Rust one with the functions here.

use core::mem::{offset_of, size_of};

use crate::{SmcParams, SmcStepF32};

/// The version of the processor-in-the-loop protocol (`SMC_PIL_*`), the fifth byte of the
/// hello.
pub const SMC_PIL_VERSION: u8 = 1;

/// Target → host at boot: `"SMCP"`, version, calibration instructions (u32) and ticks (u32).
pub const SMC_PIL_HELLO: u8 = b'H';

/// Host → target: the loop's parameters, length (u16) then the `SmcParams` bytes.
pub const SMC_PIL_PARAMS: u8 = b'P';

/// Target → host: the result (i32) of `smc_loop_init_f32` on the parameters received.
pub const SMC_PIL_READY: u8 = b'R';

/// Host → target: one sample's measured error (f32).
pub const SMC_PIL_ERROR: u8 = b'E';

/// Target → host: the step (`SmcStepF32`) and the timer ticks (u32) of the update.
pub const SMC_PIL_STEP: u8 = b'S';

/// Host → target: the run is over; the target stops.
pub const SMC_PIL_QUIT: u8 = b'Q';

/// The bytes of the hello after its tag.
pub const SMC_PIL_HELLO_BYTES: usize = 13;

/// The bytes of an `SmcParams` on the wire: its C size, the same on every target.
pub const SMC_PIL_PARAMS_BYTES: usize = 208;

/// The bytes of a step answer after its tag: the `SmcStepF32` and the ticks.
pub const SMC_PIL_STEP_BYTES: usize = 32;

const _: () = assert!(size_of::<SmcParams>() == SMC_PIL_PARAMS_BYTES);
const _: () = assert!(size_of::<SmcStepF32>() + 4 == SMC_PIL_STEP_BYTES);

/// The fields of a `#[repr(C)]` struct with their Rust types, once for both directions (a
/// field left out of the list comes back at its zero and fails the round-trip tests).
macro_rules! fields {
    ($m:ident, $($args:tt)*) => {
        $m!($($args)*;
            SmcParams: kind i32, surface i32, amplitude f64, beta1 f64, beta2 f64, beta f64,
            gamma f64, alpha f64, mass f64, gain f64, delta f64, slope f64, rate f64,
            cutoff f64, detector i32, init_phase i32, stall_window u32, hysteresis f64,
            stall_band f64, noise_gain f64, r1 f64, r2 f64, k1 f64, k2 f64, peer_slope f64,
            kp f64, kd f64, ki f64
        )
    };
}

macro_rules! encode {
    ($value:expr, $out:expr; $ty:ident: $($field:ident $t:ident),*) => {{
        $(
            let at = offset_of!($ty, $field);
            $out[at..at + size_of::<$t>()].copy_from_slice(&$value.$field.to_le_bytes());
        )*
    }};
}

macro_rules! decode {
    ($bytes:expr; $ty:ident: $($field:ident $t:ident),*) => {{
        $ty {
            $($field: {
                let at = offset_of!($ty, $field);
                let mut b = [0u8; size_of::<$t>()];
                b.copy_from_slice(&$bytes[at..at + size_of::<$t>()]);
                $t::from_le_bytes(b)
            },)*
        }
    }};
}

macro_rules! step_fields {
    ($m:ident, $($args:tt)*) => {
        $m!($($args)*;
            SmcStepF32: u_sm f32, sigma f32, w f32, sigma_m f32, branch i32, valid i32,
            sigma_m_updated i32
        )
    };
}

/// The wire bytes of `p` (its C layout, the padding zero).
pub fn params_to_bytes(p: &SmcParams) -> [u8; SMC_PIL_PARAMS_BYTES] {
    let mut out = [0u8; SMC_PIL_PARAMS_BYTES];
    fields!(encode, p, out);
    out
}

/// The parameters of their wire bytes.
pub fn params_from_bytes(b: &[u8; SMC_PIL_PARAMS_BYTES]) -> SmcParams {
    fields!(decode, b)
}

/// The wire bytes of a step answer: the step, then the timer ticks of the update.
pub fn step_to_bytes(s: &SmcStepF32, ticks: u32) -> [u8; SMC_PIL_STEP_BYTES] {
    let mut out = [0u8; SMC_PIL_STEP_BYTES];
    step_fields!(encode, s, out);
    out[SMC_PIL_STEP_BYTES - 4..].copy_from_slice(&ticks.to_le_bytes());
    out
}

/// The step and the ticks of a step answer's bytes.
pub fn step_from_bytes(b: &[u8; SMC_PIL_STEP_BYTES]) -> (SmcStepF32, u32) {
    let mut t = [0u8; 4];
    t.copy_from_slice(&b[SMC_PIL_STEP_BYTES - 4..]);
    (step_fields!(decode, b), u32::from_le_bytes(t))
}

/// The hello's payload: magic, version, calibration instructions and ticks.
pub fn hello_bytes(instructions: u32, ticks: u32) -> [u8; SMC_PIL_HELLO_BYTES] {
    let mut out = [0u8; SMC_PIL_HELLO_BYTES];
    out[..4].copy_from_slice(b"SMCP");
    out[4] = SMC_PIL_VERSION;
    out[5..9].copy_from_slice(&instructions.to_le_bytes());
    out[9..].copy_from_slice(&ticks.to_le_bytes());
    out
}

/// The calibration (instructions, ticks) of a hello's payload; `None` when its magic or
/// version is not this protocol's.
pub fn hello_from_bytes(b: &[u8; SMC_PIL_HELLO_BYTES]) -> Option<(u32, u32)> {
    if &b[..4] != b"SMCP" || b[4] != SMC_PIL_VERSION {
        return None;
    }
    let word = |at: usize| u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
    Some((word(5), word(9)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_survive_the_wire_field_for_field() {
        // every field a distinct value: a field the lists leave out comes back zero
        let mut p = crate::paper_params();
        (p.kind, p.surface, p.detector, p.init_phase, p.stall_window) = (3, 1, 2, 1, 77);
        p.ki = 0.125;
        p.hysteresis = 1e-5;
        let q = params_from_bytes(&params_to_bytes(&p));
        assert_eq!(std::format!("{q:?}"), std::format!("{p:?}"));
        for (a, b) in [
            (p.amplitude, q.amplitude),
            (p.ki, q.ki),
            (p.k2, q.k2),
            (p.hysteresis, q.hysteresis),
        ] {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        // the C layout: amplitude at 8, stall_window at 112, ki last
        let b = params_to_bytes(&p);
        assert_eq!(&b[8..16], &p.amplitude.to_le_bytes());
        assert_eq!(&b[112..116], &77u32.to_le_bytes());
        assert_eq!(&b[116..120], &[0; 4], "padding zero");
        assert_eq!(&b[200..208], &0.125f64.to_le_bytes());
    }

    #[test]
    fn steps_and_hellos_survive_the_wire() {
        let s = SmcStepF32 {
            u_sm: -0.8,
            sigma: 1.5e-3,
            w: f32::NAN,
            sigma_m: -2e-4,
            branch: 2,
            valid: 1,
            sigma_m_updated: 1,
        };
        let (t, ticks) = step_from_bytes(&step_to_bytes(&s, 0xdead_beef));
        assert_eq!(ticks, 0xdead_beef);
        assert_eq!(
            [t.u_sm, t.sigma, t.w, t.sigma_m].map(f32::to_bits),
            [s.u_sm, s.sigma, s.w, s.sigma_m].map(f32::to_bits)
        );
        assert_eq!(
            (t.branch, t.valid, t.sigma_m_updated),
            (s.branch, s.valid, s.sigma_m_updated)
        );
        assert_eq!(
            hello_from_bytes(&hello_bytes(200_000, 5_000)),
            Some((200_000, 5_000))
        );
        let mut bad = hello_bytes(1, 1);
        bad[4] = SMC_PIL_VERSION + 1;
        assert_eq!(hello_from_bytes(&bad), None);
    }
}
