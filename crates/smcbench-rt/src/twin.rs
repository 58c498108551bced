//! The digital twin: the simulated plant as a [`Rig`](crate::Rig) in another process, for
//! tests and demos of the runner. `smcbench twin --socket PATH` serves one run on a Unix
//! socket ([`serve`]); the runner connects with [`TwinRig`].
//!
//! The twin is the simulator's plant, sensor and random force of the scenario and seed,
//! stepped in the engine's order: a read measures the current state (the sensor's next
//! noise sample), a write holds the voltage over one period and integrates the plant. So a
//! runner that reads and writes once a period, with the scenario's own loop, reproduces
//! `smcbench run` sample for sample. The twin keeps its own record of what it received (the
//! simulator's metrics accumulator over the true states and the voltages applied).
//!
//! Frames (little-endian): the runner sends `b'X'` (read) and gets `b'x'` and the position
//! (f64); sends `b'U'` and the voltage (f64) and gets `b'u'` once the period is integrated;
//! sends `b'S'` (stop: output zero) and gets `b's'`, and the twin's run ends.

use std::io::{self, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::Path;
use std::time::Duration;

use serde::Serialize;
use smcbench_sim::metrics::Accumulator;
use smcbench_sim::plant::{Plant, State};
use smcbench_sim::sensor::{RandomForce, Sensor};
use smcbench_sim::{RunSummary, ValidScenario};

use crate::{RigError, Timed};

const READ: u8 = b'X';
const READ_ACK: u8 = b'x';
const WRITE: u8 = b'U';
const WRITE_ACK: u8 = b'u';
const STOP: u8 = b'S';
const STOP_ACK: u8 = b's';

/// The runner's side: the twin as a [`Rig`](crate::Rig).
pub struct TwinRig {
    link: UnixStream,
}

impl TwinRig {
    /// Connects to the twin at `socket`; every answer must come within `timeout` (a twin
    /// that stops answering makes the call fail instead of hanging; give it a few times the
    /// watchdog, so that a late answer is the watchdog's to report).
    pub fn connect(socket: &Path, timeout: Duration) -> io::Result<Self> {
        let link = UnixStream::connect(socket)?;
        link.set_read_timeout(Some(timeout))?;
        link.set_write_timeout(Some(timeout))?;
        Ok(Self { link })
    }

    fn ask(&mut self, frame: &[u8], ack: u8) -> Result<[u8; 8], RigError> {
        self.link
            .write_all(frame)
            .map_err(|e| link_error("send", e))?;
        let mut tag = [0u8; 1];
        self.link
            .read_exact(&mut tag)
            .map_err(|e| link_error("answer", e))?;
        if tag[0] != ack {
            return Err(RigError(format!(
                "the twin answered 0x{:02x} where 0x{ack:02x} was expected",
                tag[0]
            )));
        }
        let mut value = [0u8; 8];
        if ack == READ_ACK {
            self.link
                .read_exact(&mut value)
                .map_err(|e| link_error("answer", e))?;
        }
        Ok(value)
    }
}

fn link_error(what: &str, e: io::Error) -> RigError {
    RigError(match e.kind() {
        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut => {
            format!("the twin did not {what} in time")
        }
        io::ErrorKind::UnexpectedEof => "the twin closed the link".into(),
        _ => format!("the twin's link: {e}"),
    })
}

impl crate::Rig for TwinRig {
    fn read_position(&mut self) -> Result<Timed<f64>, RigError> {
        let v = self.ask(&[READ], READ_ACK)?;
        Ok(Timed::now(f64::from_le_bytes(v)))
    }

    fn write_voltage(&mut self, u: f64) -> Result<Duration, RigError> {
        let mut frame = [0u8; 9];
        frame[0] = WRITE;
        frame[1..].copy_from_slice(&u.to_le_bytes());
        self.ask(&frame, WRITE_ACK)?;
        Ok(crate::now())
    }

    fn stop(&mut self) -> Result<(), RigError> {
        // after a late answer the link may still hold it: skip whole frames up to the stop's
        self.link
            .write_all(&[STOP])
            .map_err(|e| link_error("send", e))?;
        loop {
            let mut tag = [0u8; 1];
            self.link
                .read_exact(&mut tag)
                .map_err(|e| link_error("answer", e))?;
            match tag[0] {
                STOP_ACK => return Ok(()),
                READ_ACK => {
                    let mut value = [0u8; 8];
                    self.link
                        .read_exact(&mut value)
                        .map_err(|e| link_error("answer", e))?;
                }
                WRITE_ACK => {}
                other => {
                    return Err(RigError(format!(
                        "the twin answered 0x{other:02x} to the stop frame"
                    )))
                }
            }
        }
    }
}

/// A fault the twin injects on purpose, to test a runner's stop paths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// From read number K on, never answer.
    Stall(u64),
    /// Read number K measures NaN.
    Nan(u64),
    /// Read number K answers after this many milliseconds.
    Slow(u64, u64),
}

impl std::str::FromStr for Fault {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = || format!("{s:?}: expected stall@K, nan@K or slow@K:MS");
        let (kind, rest) = s.split_once('@').ok_or_else(expected)?;
        let int = |v: &str, what: &str| {
            v.parse::<u64>()
                .map_err(|_| format!("{s:?}: {what} must be a whole number, not {v:?}"))
        };
        match (kind, rest.split_once(':')) {
            ("stall", None) => Ok(Self::Stall(int(rest, "K")?)),
            ("nan", None) => Ok(Self::Nan(int(rest, "K")?)),
            ("slow", Some((k, ms))) => Ok(Self::Slow(int(k, "K")?, int(ms, "MS")?)),
            _ => Err(expected()),
        }
    }
}

/// What the twin received and did: its own record of the run.
#[derive(Clone, Debug, Serialize)]
pub struct TwinRecord {
    /// Periods integrated (voltages received).
    pub periods: u64,
    /// Whether the runner ended with the stop frame (output to zero), rather than by
    /// closing the link.
    pub stopped_cleanly: bool,
    /// E = T·Σ|u − u_gr| over the voltages received \[V·s\] (the simulator's accumulator).
    pub energy: f64,
    /// Changes of the voltage received.
    pub commutations: u64,
    /// For a run of every period of the scenario: its run summary from the true states and
    /// the voltages received (the controller named "twin"; the σ_M updates are not seen by
    /// the twin and count 0); null for a shorter run.
    pub summary: Option<RunSummary>,
}

/// Serves one runner on `listener`: the plant of `scenario` with `seed`, until the stop
/// frame, the link closing or the scenario's samples running out.
pub fn serve(
    listener: &UnixListener,
    scenario: &ValidScenario,
    seed: u64,
    fault: Option<Fault>,
) -> io::Result<TwinRecord> {
    smcbench_sim::plants::require_voice_coil(scenario, "the twin")
        .map_err(|e| io::Error::new(io::ErrorKind::InvalidInput, e.to_string()))?;
    let (mut link, _) = listener.accept()?;
    let s = scenario;
    let n = s.samples();
    let plant = Plant::new(s);
    let mut sensor = Sensor::new(s, seed);
    let mut random = RandomForce::new(s, seed);
    let mut state: State = Plant::initial_state(s);
    // (x, ẋ, x_meas, u) of each period, for the record at the end
    let mut periods: Vec<[f64; 4]> = Vec::with_capacity(n.min(crate::MAX_PERIODS) as usize);
    let mut reads = 0u64;
    let mut x_meas = f64::NAN;
    let mut stopped_cleanly = false;
    let mut tag = [0u8; 1];
    // the runner going away (a killed runner, one that gave up on a late answer) ends the
    // run like the link closing: the record covers what was received
    let gone = |e: &io::Error| {
        matches!(
            e.kind(),
            io::ErrorKind::UnexpectedEof
                | io::ErrorKind::BrokenPipe
                | io::ErrorKind::ConnectionReset
        )
    };
    loop {
        match link.read_exact(&mut tag) {
            Ok(()) => {}
            Err(e) if gone(&e) => break,
            Err(e) => return Err(e),
        }
        match tag[0] {
            READ => {
                if matches!(fault, Some(Fault::Stall(f)) if reads >= f) {
                    // the fault: keep the link open and never answer, until the runner
                    // gives up and closes it
                    let mut sink = Vec::new();
                    let _ = link.read_to_end(&mut sink);
                    break;
                }
                if let Some(Fault::Slow(k, ms)) = fault {
                    if k == reads {
                        std::thread::sleep(Duration::from_millis(ms));
                    }
                }
                x_meas = sensor.measure(state.x);
                let x = if fault == Some(Fault::Nan(reads)) {
                    f64::NAN
                } else {
                    x_meas
                };
                reads += 1;
                let mut frame = [0u8; 9];
                frame[0] = READ_ACK;
                frame[1..].copy_from_slice(&x.to_le_bytes());
                match link.write_all(&frame) {
                    Err(e) if gone(&e) => break,
                    r => r?,
                }
            }
            WRITE => {
                let mut b = [0u8; 8];
                match link.read_exact(&mut b) {
                    Err(e) if gone(&e) => break,
                    r => r?,
                }
                let u = f64::from_le_bytes(b);
                // past the scenario's samples too: the runner decides how long the run is,
                // up to what one run logs
                if periods.len() as u64 >= crate::MAX_PERIODS {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidData,
                        format!("the runner sent more than {} periods", crate::MAX_PERIODS),
                    ));
                }
                periods.push([state.x, state.xdot, x_meas, u]);
                plant.step(&mut state, u, random.next_force());
                match link.write_all(&[WRITE_ACK]) {
                    Err(e) if gone(&e) => break,
                    r => r?,
                }
            }
            STOP => {
                stopped_cleanly = true;
                let _ = link.write_all(&[STOP_ACK]);
                break;
            }
            other => {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    format!("the runner sent 0x{other:02x}, no frame of the twin's protocol"),
                ))
            }
        }
    }
    let k = periods.len() as u64;
    let u_gr = s.plant.gravity_compensation;
    let mut acc = Accumulator::new(
        k,
        s.sensor.rate,
        s.reference,
        s.metrics.band * s.step_size(),
        s.metrics.steady_from,
        s.metrics.chatter_min_freq,
    );
    for (i, &[x, xdot, x_meas, u]) in periods.iter().enumerate() {
        if !(x.is_finite() && xdot.is_finite()) {
            acc.diverge(i as u64);
            break;
        }
        acc.push(i as u64, x, xdot, x_meas, u - u_gr, u, false, true);
    }
    let energy = acc.energy();
    let metrics = acc.finish(s.sensor.rate);
    Ok(TwinRecord {
        periods: k,
        stopped_cleanly,
        energy,
        commutations: metrics.commutations,
        summary: (k == n).then(|| RunSummary::named(s, "twin", None, seed, &metrics)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse_and_bad_ones_say_the_forms() {
        assert_eq!("stall@5".parse(), Ok(Fault::Stall(5)));
        assert_eq!("nan@0".parse(), Ok(Fault::Nan(0)));
        assert_eq!("slow@7:20".parse(), Ok(Fault::Slow(7, 20)));
        for bad in [
            "stall",
            "stall@x",
            "slow@3",
            "nan@1:2",
            "hang@3",
            "slow@1:-2",
        ] {
            let e = bad.parse::<Fault>().unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
    }
}
