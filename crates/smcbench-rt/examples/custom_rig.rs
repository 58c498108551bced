//! How to put your own DAQ behind the runner: implement [`Rig`] (read the position, write the
//! voltage, both time-stamped; `stop` puts the output to zero), then call
//! [`smcbench_rt::run`] with the scenario's loop. The "DAQ" here is a stand-in (a 16-bit
//! position encoder and DAC over an ideal moving mass) so that the example runs anywhere:
//! replace `Daq`'s three methods with your driver's calls and keep the rest.
//!
//! `cargo run --release -p smcbench-rt --example custom_rig`

use std::time::Duration;

use smcbench_rt::{Config, Limits, Realtime, Rig, RigError, ScenarioLoop, Timed};
use smcbench_sim::Scenario;

/// Your driver. Here: counts in and out, over a moving mass (0.538 kg, 3.28 N/V).
struct Daq {
    x: f64,
    v: f64,
    volts: f64,
    last: Option<Duration>,
}

impl Daq {
    /// The encoder's count (1 µm per count).
    fn read_encoder(&mut self) -> Result<i32, String> {
        // the stand-in's physics: integrate since the last read under the held voltage
        let now = smcbench_rt::now();
        if let Some(t) = self.last {
            let dt = (now - t).as_secs_f64().min(1e-3);
            self.v += dt * 3.28 * self.volts / 0.538;
            self.x += dt * self.v;
        }
        self.last = Some(now);
        Ok((self.x * 1e6).round() as i32)
    }
    /// The DAC's code for ±10 V on 16 bits.
    fn write_dac(&mut self, code: i16) -> Result<(), String> {
        self.volts = code as f64 * 10.0 / 32767.0;
        Ok(())
    }
}

/// The rig: units and time stamps around the driver.
struct MyRig {
    daq: Daq,
}

impl Rig for MyRig {
    fn read_position(&mut self) -> Result<Timed<f64>, RigError> {
        let counts = self.daq.read_encoder().map_err(RigError)?;
        // stamp it right after the read (a driver with hardware time stamps maps its own)
        Ok(Timed::now(counts as f64 * 1e-6))
    }

    fn write_voltage(&mut self, u: f64) -> Result<Duration, RigError> {
        let code = (u / 10.0 * 32767.0).round().clamp(-32767.0, 32767.0) as i16;
        self.daq.write_dac(code).map_err(RigError)?;
        Ok(smcbench_rt::now())
    }

    fn stop(&mut self) -> Result<(), RigError> {
        self.daq.write_dac(0).map_err(RigError)
    }
}

fn main() {
    // the paper's ES-SOSMC, 0.3 s, no gravity compensation for the stand-in mass
    let s = Scenario::from_toml(
        smcbench_sim::DEFAULT_SCENARIO,
        "custom rig",
        &[
            "duration=0.3".into(),
            "metrics.steady_from=0.25".into(),
            "plant.gravity_compensation=0".into(),
        ],
    )
    .expect("the scenario is valid");
    let mut control = ScenarioLoop::new(&s, s.controller.kind).expect("the loop builds");
    let limits = Limits {
        position: (-0.005, 0.025),
        voltage: 2.0,
        watchdog: Duration::from_millis(5),
    };
    for note in Realtime::default().apply() {
        println!("{note}");
    }
    let mut rig = MyRig {
        daq: Daq {
            x: 0.0,
            v: 0.0,
            volts: 0.0,
            last: None,
        },
    };
    let record = smcbench_rt::run(&Config::of(&s, limits), &mut control, &mut rig);
    print!("{}", record.lateness.render());
    let last = record.rows.last().map_or(f64::NAN, |r| r.x_meas);
    println!(
        "{} periods, stopped: {:?}, output zeroed: {:?}, x = {:.3} mm at the end",
        record.rows.len(),
        record.stop.map(|s| s.reason.to_string()),
        record.zeroed,
        last * 1e3
    );
    // the step to 15 mm is reached (the encoder's 1 µm resolution aside)
    std::process::exit(if (last - 0.015).abs() < 5e-4 { 0 } else { 1 });
}
