//! `smcbench pil`: processor in the loop. The simulator's plant, sensor and noise on the host;
//! the f32 control loop in a firmware on an emulated Cortex-M4F (QEMU `mps2-an386`), over
//! its UART0 as a Unix socket, one frame each way per sample (the protocol of
//! `smcbench_ffi::pil`, docs/pil.md). The run is [`Engine::run_remote`]: with the firmware's
//! loop built from `smcbench_ffi::params_of` of the simulator's own, its trace and metrics
//! equal `smcbench run --set controller.precision=f32` bit for bit.

use std::io::{self, Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use serde::Serialize;
use smcbench_analysis::fmt::{compact, num};
use smcbench_analysis::output::write_atomic;
use smcbench_analysis::trace::CsvTrace;
use smcbench_core::controller::Step;
use smcbench_core::Branch;
use smcbench_ffi::pil::{
    self, SMC_PIL_ERROR, SMC_PIL_HELLO, SMC_PIL_HELLO_BYTES, SMC_PIL_PARAMS, SMC_PIL_PARAMS_BYTES,
    SMC_PIL_QUIT, SMC_PIL_READY, SMC_PIL_STEP, SMC_PIL_STEP_BYTES,
};
use smcbench_sim::{Engine, RemoteLoop, RunSummary, Stopped};

use crate::cli::PilArgs;
use crate::error::{CliError, Result};

/// The files `pil --out` writes.
pub const FILES: &[&str] = &["summary.json", "trace.csv", "pil.json"];

/// The emulated board: an MPS2 with a Cortex-M4F (AN386), its UART0 the link.
const MACHINE: &str = "mps2-an386";

/// How long QEMU may take to start and connect, and to stop after the quit frame.
const START: Duration = Duration::from_secs(20);

/// Why the firmware's answer failed.
#[derive(Debug)]
enum LinkError {
    /// Nothing (complete) within the deadline.
    Timeout(Duration),
    /// The link closed: QEMU exited or the firmware stopped.
    Closed,
    /// A frame of another kind than the one expected.
    Tag { expected: u8, got: u8 },
    /// A step field outside its values.
    Field { name: &'static str, value: i32 },
    /// A non-finite control output.
    NonFinite(f32),
    /// The socket failed otherwise.
    Io(io::Error),
}

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Timeout(d) => write!(
                f,
                "did not answer within the deadline of {} s (--deadline)",
                compact(d.as_secs_f64())
            ),
            Self::Closed => f.write_str("closed the link (QEMU exited, or the firmware stopped)"),
            Self::Tag { expected, got } => write!(
                f,
                "answered a frame tagged {} where {} was expected: not the PIL protocol, or a corrupted link",
                tag(*got),
                tag(*expected)
            ),
            Self::Field { name, value } => write!(
                f,
                "answered {name} = {value}, which is no {name} of the protocol (a corrupted answer)"
            ),
            Self::NonFinite(u) => write!(f, "answered a non-finite control output u_sm = {u}"),
            Self::Io(e) => write!(f, "link failed: {e}"),
        }
    }
}

/// A tag for messages: its character when printable.
fn tag(b: u8) -> String {
    if b.is_ascii_graphic() {
        format!("'{}' (0x{b:02x})", b as char)
    } else {
        format!("0x{b:02x}")
    }
}

impl From<io::Error> for LinkError {
    fn from(e: io::Error) -> Self {
        match e.kind() {
            io::ErrorKind::UnexpectedEof
            | io::ErrorKind::BrokenPipe
            | io::ErrorKind::ConnectionReset => Self::Closed,
            _ => Self::Io(e),
        }
    }
}

/// The firmware in QEMU and the link to it; QEMU is killed when this is dropped.
struct Target {
    qemu: Child,
    link: UnixStream,
    deadline: Duration,
    /// QEMU's stdout and stderr (for the messages of a firmware that fails).
    log: PathBuf,
    /// Instructions per timer tick, from the hello's calibration.
    per_tick: f64,
    /// Every update's timer ticks.
    ticks: Vec<u32>,
    /// The socket's directory, removed with the target.
    _dir: tempfile::TempDir,
}

impl Target {
    /// Starts `firmware` in `qemu` and waits for its hello.
    fn start(qemu: &Path, firmware: &Path, deadline: Duration) -> Result<Self> {
        let dir = tempfile::Builder::new()
            .prefix("smcbench-pil")
            .tempdir()
            .map_err(|e| CliError::fail(format!("pil: a temporary directory: {e}")))?;
        let socket = dir.path().join("uart0.sock");
        let listener = UnixListener::bind(&socket)
            .map_err(|e| CliError::fail(format!("pil: {}: {e}", socket.display())))?;
        let log = dir.path().join("qemu.log");
        let out = std::fs::File::create(&log)
            .map_err(|e| CliError::fail(format!("pil: {}: {e}", log.display())))?;
        let err = out
            .try_clone()
            .map_err(|e| CliError::fail(format!("pil: {}: {e}", log.display())))?;
        let mut qemu = Command::new(qemu)
            .args(["-machine", MACHINE, "-cpu", "cortex-m4"])
            .args(["-display", "none", "-monitor", "none", "-serial", "chardev:uart0"])
            .arg("-chardev")
            .arg(format!("socket,id=uart0,path={}", socket.display()))
            .args(["-semihosting-config", "enable=on,target=native"])
            // one instruction per virtual nanosecond: the timer counts instructions
            .args(["-icount", "shift=0"])
            .arg("-kernel")
            .arg(firmware)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(err)
            .spawn()
            .map_err(|e| {
                CliError::fail(format!(
                    "pil: cannot start {} ({e}): install QEMU (Debian: apt-get install qemu-system-arm) or pass --qemu",
                    qemu.display()
                ))
            })?;
        let link = match accept(&listener, &mut qemu) {
            Ok(link) => link,
            Err(status) => {
                let _ = qemu.kill();
                let _ = qemu.wait();
                return Err(CliError::fail(format!(
                    "pil: QEMU did not connect to the firmware's UART ({}){}",
                    status,
                    log_tail(&log)
                )));
            }
        };
        let mut t = Self {
            qemu,
            link,
            deadline,
            log,
            per_tick: 0.0,
            ticks: Vec::new(),
            _dir: dir,
        };
        t.link
            .set_read_timeout(Some(deadline))
            .map_err(|e| CliError::fail(format!("pil: the link: {e}")))?;
        let hello = t
            .expect(SMC_PIL_HELLO)
            .and_then(|()| t.read::<SMC_PIL_HELLO_BYTES>());
        let calibration = hello.map(|b| pil::hello_from_bytes(&b));
        match calibration {
            Ok(Some((instructions, ticks))) if ticks > 0 => {
                t.per_tick = instructions as f64 / ticks as f64;
                Ok(t)
            }
            Ok(_) => Err(t.failure(
                "said hello in another version of the protocol, or with an invalid calibration",
            )),
            Err(e) => Err(t.failure(&format!(
                "did not say hello: is it a PIL firmware (examples/firmware, bin pil)? It {e}"
            ))),
        }
    }

    /// Sends the loop's parameters; the firmware's `smc_loop_init_f32` result.
    fn init(&mut self, params: &smcbench_ffi::SmcParams) -> std::result::Result<i32, LinkError> {
        let mut frame = vec![SMC_PIL_PARAMS];
        frame.extend_from_slice(&(SMC_PIL_PARAMS_BYTES as u16).to_le_bytes());
        frame.extend_from_slice(&pil::params_to_bytes(params));
        self.link.write_all(&frame)?;
        self.expect(SMC_PIL_READY)?;
        Ok(i32::from_le_bytes(self.read::<4>()?))
    }

    /// Reads the next tag and fails unless it is `expected`.
    fn expect(&mut self, expected: u8) -> std::result::Result<(), LinkError> {
        let [got] = self.read::<1>()?;
        if got != expected {
            return Err(LinkError::Tag { expected, got });
        }
        Ok(())
    }

    /// The next `N` bytes, each read within the deadline.
    fn read<const N: usize>(&mut self) -> std::result::Result<[u8; N], LinkError> {
        let mut b = [0u8; N];
        match self.link.read_exact(&mut b) {
            Ok(()) => Ok(b),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Err(LinkError::Timeout(self.deadline))
            }
            Err(e) => Err(e.into()),
        }
    }

    /// A failure of the firmware: `what` it did, then [`Target::kill`]'s account.
    fn failure(&mut self, what: &str) -> CliError {
        CliError::fail(format!("pil: the firmware {what}{}", self.kill()))
    }

    /// Stops QEMU; QEMU's exit status when it had exited by itself, and its output, for a
    /// message.
    fn kill(&mut self) -> String {
        let status = match self.qemu.try_wait() {
            Ok(Some(s)) => format!(" (QEMU: {s})"),
            _ => String::new(),
        };
        let _ = self.qemu.kill();
        let _ = self.qemu.wait();
        format!("{status}{}", log_tail(&self.log))
    }

    /// Sends the quit frame and waits for QEMU to stop, with the firmware's exit status.
    fn quit(mut self) -> Result<ExitStatus> {
        let _ = self.link.write_all(&[SMC_PIL_QUIT]);
        let start = Instant::now();
        loop {
            match self.qemu.try_wait() {
                Ok(Some(status)) => return Ok(status),
                Ok(None) if start.elapsed() < START => std::thread::sleep(Duration::from_millis(5)),
                _ => return Err(self.failure("did not stop after the quit frame")),
            }
        }
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        if let Ok(None) = self.qemu.try_wait() {
            let _ = self.qemu.kill();
            let _ = self.qemu.wait();
        }
    }
}

impl RemoteLoop for Target {
    type Error = LinkError;

    fn update(&mut self, _k: u64, e: f32) -> std::result::Result<Step<f32>, LinkError> {
        let mut frame = [0u8; 5];
        frame[0] = SMC_PIL_ERROR;
        frame[1..].copy_from_slice(&e.to_le_bytes());
        self.link.write_all(&frame)?;
        self.expect(SMC_PIL_STEP)?;
        let (s, ticks) = pil::step_from_bytes(&self.read::<SMC_PIL_STEP_BYTES>()?);
        let flag = |name, value: i32| match value {
            0 | 1 => Ok(value == 1),
            _ => Err(LinkError::Field { name, value }),
        };
        let branch = Branch::from_code(s.branch).ok_or(LinkError::Field {
            name: "branch",
            value: s.branch,
        })?;
        let (valid, sigma_m_updated) = (
            flag("valid", s.valid)?,
            flag("sigma_m_updated", s.sigma_m_updated)?,
        );
        if !s.u_sm.is_finite() {
            return Err(LinkError::NonFinite(s.u_sm));
        }
        self.ticks.push(ticks);
        Ok(Step {
            u_sm: s.u_sm,
            e,
            w: s.w,
            sigma: s.sigma,
            sigma_m: s.sigma_m,
            branch,
            sigma_m_updated,
            valid,
        })
    }
}

/// Waits for QEMU to connect; the reason when it exits first or takes too long.
fn accept(listener: &UnixListener, qemu: &mut Child) -> std::result::Result<UnixStream, String> {
    listener.set_nonblocking(true).map_err(|e| e.to_string())?;
    let start = Instant::now();
    loop {
        match listener.accept() {
            Ok((stream, _)) => {
                stream.set_nonblocking(false).map_err(|e| e.to_string())?;
                return Ok(stream);
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
            Err(e) => return Err(e.to_string()),
        }
        if let Ok(Some(status)) = qemu.try_wait() {
            return Err(format!("it exited: {status}"));
        }
        if start.elapsed() > START {
            return Err(format!("not within {} s", START.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// What QEMU printed (its first and last lines when long), for a message.
fn log_tail(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let shown = match lines.len() {
        0 => return String::new(),
        n if n <= 8 => lines.join("\n  "),
        n => format!(
            "{}\n  … ({} lines)\n  {}",
            lines[..4].join("\n  "),
            n - 8,
            lines[n - 4..].join("\n  ")
        ),
    };
    format!("; QEMU printed:\n  {shown}")
}

/// The target's side of a PIL run: what `pil.json` holds and `--json` prints as `"pil"`.
#[derive(Debug, Serialize)]
struct PilReport {
    /// The firmware's path, as given.
    firmware: String,
    /// The emulated machine and how time is counted.
    machine: &'static str,
    /// Updates answered.
    updates: usize,
    /// The timer's resolution: instructions per SysTick tick (calibrated by the firmware).
    instructions_per_tick: f64,
    /// Instructions of one `smc_loop_update_f32`: min, mean, max (null without updates).
    update_instructions: Option<Spread>,
    /// The clock the period share assumes \[MHz\].
    clock_mhz: f64,
    /// The control period \[µs\].
    period_us: f64,
    /// Share of the period one update takes at `clock_mhz`, at one cycle per instruction (a
    /// lower bound: loads, taken branches and divisions take more on a Cortex-M4F): mean and
    /// max (null without updates).
    period_share: Option<MeanMax>,
    /// Host wall time per sample, the emulated link included \[ms\].
    wall_ms_per_sample: Option<f64>,
    /// Where the firmware stopped the run: null for a complete run.
    stopped: Option<StoppedAt>,
}

#[derive(Debug, Serialize)]
struct Spread {
    min: f64,
    mean: f64,
    max: f64,
}

#[derive(Debug, Serialize)]
struct MeanMax {
    mean: f64,
    max: f64,
}

#[derive(Debug, Serialize)]
struct StoppedAt {
    sample: u64,
    t: f64,
    reason: String,
}

/// The report of `target`'s updates.
fn report(a: &PilArgs, t: &Target, rate: f64, wall: Duration) -> PilReport {
    let n = t.ticks.len();
    let ins = |ticks: u32| ticks as f64 * t.per_tick;
    let spread = (n > 0).then(|| {
        let sum: f64 = t.ticks.iter().map(|&k| ins(k)).sum();
        Spread {
            min: ins(t.ticks.iter().copied().min().unwrap_or(0)),
            mean: sum / n as f64,
            max: ins(t.ticks.iter().copied().max().unwrap_or(0)),
        }
    });
    let period_us = 1e6 / rate;
    let share = |ins: f64| ins / a.clock_mhz / period_us;
    PilReport {
        firmware: a.firmware.display().to_string(),
        machine: "QEMU mps2-an386 (Cortex-M4F), -icount shift=0: one instruction per virtual ns",
        updates: n,
        instructions_per_tick: t.per_tick,
        period_share: spread.as_ref().map(|s| MeanMax {
            mean: share(s.mean),
            max: share(s.max),
        }),
        update_instructions: spread,
        clock_mhz: a.clock_mhz,
        period_us,
        wall_ms_per_sample: (n > 0).then(|| wall.as_secs_f64() * 1e3 / n as f64),
        stopped: None,
    }
}

/// The report's lines for a terminal.
fn render_report(r: &PilReport) -> String {
    let mut out = format!("\ntarget: {}, firmware {}\n", r.machine, r.firmware);
    if let (Some(s), Some(p)) = (&r.update_instructions, &r.period_share) {
        out += &format!(
            "  {} updates (smc_loop_update_f32): {:.0} / {:.0} / {:.0} instructions (min / mean / max; the timer resolves {:.0})\n",
            r.updates, s.min, s.mean, s.max, r.instructions_per_tick
        );
        out += &format!(
            "  at {} MHz and one cycle per instruction: {:.2} % of the {} µs period on average, {:.2} % at most\n",
            compact(r.clock_mhz),
            100.0 * p.mean,
            compact(r.period_us),
            100.0 * p.max
        );
    }
    if let Some(ms) = r.wall_ms_per_sample {
        out += &format!(
            "  host wall time {} ms per sample, the emulated link included\n",
            num(ms)
        );
    }
    out
}

/// Runs the command.
pub fn run(a: PilArgs) -> Result<()> {
    let mut magic = [0u8; 4];
    match std::fs::File::open(&a.firmware).and_then(|mut f| f.read_exact(&mut magic)) {
        Ok(()) if &magic == b"\x7fELF" => {}
        Ok(()) => {
            return Err(CliError::bad(format!(
                "--firmware {}: not an ELF file (a firmware for QEMU's {MACHINE}, e.g. examples/firmware's bin pil)",
                a.firmware.display()
            )))
        }
        Err(e) => {
            return Err(CliError::bad(format!(
                "--firmware {}: {e} (build one: cd examples/firmware && cargo build --release --bin pil)",
                a.firmware.display()
            )))
        }
    }
    let out = match &a.out {
        Some(dir) => Some(super::output_dir(
            dir,
            FILES,
            [a.scenario.scenario.as_deref(), Some(a.firmware.as_path())]
                .into_iter()
                .flatten(),
        )?),
        None => None,
    };
    // the firmware computes in f32: the scenario's loop does too, as `run --set
    // controller.precision=f32` (the last override wins)
    let mut args = a.scenario.clone();
    args.overrides.push("controller.precision=\"f32\"".into());
    let scenario = super::run::run_scenario(&args, a.controller)?;
    let kind = scenario.controller.kind;
    let seed = scenario.seed;
    let engine = Engine::new(&scenario, kind)?;
    let params =
        smcbench_ffi::params_of(&kind.control_loop(scenario.parts()).map_err(|e| {
            CliError::bad(format!("the scenario's controller does not build: {e}"))
        })?);

    let deadline = Duration::from_secs_f64(a.deadline);
    let mut target = Target::start(&a.qemu, &a.firmware, deadline)?;
    match target.init(&params) {
        Ok(0) => {}
        Ok(code) => {
            return Err(target.failure(&format!(
                "refused the loop's parameters: smc_loop_init_f32 returned {code} ({})",
                smcbench_ffi::error_message(code).to_string_lossy()
            )))
        }
        Err(e) => return Err(target.failure(&format!("{e} to the parameters frame"))),
    }

    let mut trace = match &out {
        Some(o) => Some(CsvTrace::create(&o.path().join("trace.csv"), seed)?),
        None => None,
    };
    let start = Instant::now();
    let result = match &mut trace {
        Some(tr) => engine.run_remote(seed, tr, &mut target),
        None => engine.run_remote(seed, &mut (), &mut target),
    };
    let wall = start.elapsed();
    let rate = scenario.sensor.rate;
    let mut rep = report(&a, &target, rate, wall);
    // a complete run's summary, or where and why the firmware stopped it
    let outcome = match result {
        Ok(m) => {
            let status = target.quit()?;
            if !status.success() {
                return Err(CliError::fail(format!(
                    "pil: the firmware exited with {status} after the run"
                )));
            }
            Ok(engine.summary(seed, &m))
        }
        Err(Stopped { k, error }) => {
            let reason = format!("the firmware {error}");
            rep.stopped = Some(StoppedAt {
                sample: k,
                t: k as f64 / rate,
                reason: reason.clone(),
            });
            Err((k, reason, target.kill()))
        }
    };
    if let Some(o) = out {
        if let Some(tr) = trace {
            tr.finish()?;
        }
        if let Ok(s) = &outcome {
            let json = serde_json::to_vec_pretty(s).map_err(|e| CliError::fail(e.to_string()))?;
            write_atomic(&o.path().join("summary.json"), &json)?;
        }
        let json = serde_json::to_vec_pretty(&rep).map_err(|e| CliError::fail(e.to_string()))?;
        write_atomic(&o.path().join("pil.json"), &json)?;
        super::finish_output(o)?;
    }
    let summary = match outcome {
        Ok(s) => s,
        Err((k, reason, qemu)) => {
            return Err(CliError::fail(format!(
                "pil: sample {k} (t = {} s): {reason}; the run stopped there{}{qemu}",
                compact(k as f64 / rate),
                match &a.out {
                    Some(dir) => format!(", its trace so far is in {}/trace.csv", dir.display()),
                    None => String::new(),
                },
            )))
        }
    };
    if a.json {
        #[derive(Serialize)]
        struct Both<'a> {
            run: &'a RunSummary,
            pil: &'a PilReport,
        }
        super::print_json(&Both {
            run: &summary,
            pil: &rep,
        })?;
    } else {
        let mut text = super::run::render_summary(&summary, crate::table::width());
        text += &render_report(&rep);
        if let Some(dir) = &a.out {
            text += &format!(
                "wrote {0}/trace.csv, {0}/summary.json and {0}/pil.json\n",
                dir.display()
            );
        }
        super::print_out(&text)?;
    }
    super::run::diverged_exit(&summary, a.allow_diverged)
}

#[cfg(test)]
mod tests {
    use super::*;
    use smcbench_sim::{ControllerKind, Scenario};

    /// The firmware's loop is the simulator's: for every kind and detector of a scenario, the
    /// C ABI builds from `params_of` the same f32 loop as `controller.precision = "f32"`.
    #[test]
    fn the_firmwares_loop_is_the_scenarios_for_every_kind_and_detector() {
        for detector in ["sample", "hysteresis", "stall", "adaptive"] {
            for kind in ControllerKind::ALL {
                let s = Scenario::from_toml(
                    "",
                    "t",
                    &[
                        format!("controller.detector=\"{detector}\""),
                        "controller.hysteresis=2e-5".into(),
                        "controller.precision=\"f32\"".into(),
                    ],
                )
                .unwrap();
                let host = kind.control_loop_f32(s.parts()).unwrap();
                let p = smcbench_ffi::params_of(&kind.control_loop(s.parts()).unwrap());
                assert_eq!(smcbench_ffi::loop_f32(&p), Ok(host), "{kind:?} {detector}");
            }
        }
    }

    #[test]
    fn link_errors_say_what_the_firmware_did() {
        let t = LinkError::Tag {
            expected: SMC_PIL_STEP,
            got: b'g',
        };
        assert!(t.to_string().contains("'g' (0x67) where 'S' (0x53)"), "{t}");
        let f = LinkError::Field {
            name: "branch",
            value: 9,
        };
        assert!(f.to_string().contains("branch = 9"), "{f}");
        assert!(LinkError::NonFinite(f32::NAN).to_string().contains("NaN"));
        assert!(LinkError::Timeout(Duration::from_millis(1500))
            .to_string()
            .contains("1.5 s (--deadline)"));
        assert_eq!(tag(0), "0x00");
    }
}
