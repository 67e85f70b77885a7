//! The six-bar's FMU face (external controller): the host sends the crank torque the motor is
//! asked for (saturated by the motor at `motor.peak_torque_nm`), and reads what the paper's
//! controller reads: the crank encoder and the braces' load cells.

use super::controller::{Command, Sensors};
use super::setup::Setup;
use crate::error::Result;
use crate::robots::fmi::{External, Port, Remote, Signal};
use crate::robots::RunOutput;

/// Outputs in the order [`read`] writes them.
const OUTPUTS: [(&str, &str, &str); 5] = [
    (
        "encoder.crank.angle",
        "rad",
        "Crank encoder: its angle from heel strike, quantised (sensors.encoder_counts_per_turn)",
    ),
    (
        "load_cell.right.thigh",
        "N",
        "Thigh brace load cell F_th of the right (or only) leg, with its noise; 0 without a human",
    ),
    (
        "load_cell.right.shank",
        "N",
        "Shank brace load cell F_sh of the right (or only) leg",
    ),
    (
        "load_cell.left.thigh",
        "N",
        "Thigh brace load cell of the left leg (0 on the one-leg trainer)",
    ),
    (
        "load_cell.left.shank",
        "N",
        "Shank brace load cell of the left leg (0 on the one-leg trainer)",
    ),
];

fn read(s: &Sensors, out: &mut [f64]) {
    let c = s.load_cells_n;
    out.copy_from_slice(&[s.crank_rad, c[0][0], c[0][1], c[1][0], c[1][1]]);
}

fn command(u: &[f64]) -> Command {
    Command {
        torque_nm: u[0],
        ..Command::default()
    }
}

impl External for Setup {
    fn inputs(&self) -> Vec<Signal> {
        vec![Signal::new(
            "crank.torque",
            "N.m",
            "Crank torque asked of the motor, held over the step (saturated at motor.peak_torque_nm)",
        )]
    }

    fn outputs(&self) -> Vec<Signal> {
        OUTPUTS
            .iter()
            .map(|(n, u, d)| Signal::new(*n, u, *d))
            .collect()
    }

    fn parameters(&self) -> Vec<(&'static str, Signal)> {
        let f = &self.file;
        let p = Signal::parameter;
        let mut v = vec![p(
            "motor.peak_torque_nm",
            "N.m",
            "Motor saturation",
            f.motor.peak_torque_nm,
        )];
        if let Some(h) = &f.human {
            v.push(p(
                "human.effort",
                "",
                "The subject's effort, 0 (relaxed) to 1 (walks)",
                h.effort,
            ));
            v.push(p(
                "human.kp_nm_per_rad",
                "N.m/rad",
                "The subject's joint stiffness about their path",
                h.kp_nm_per_rad,
            ));
            v.push(p(
                "human.kd_nms_per_rad",
                "N.m.s/rad",
                "The subject's joint damping",
                h.kd_nms_per_rad,
            ));
        }
        if let Some(b) = &f.braces {
            v.push(p(
                "braces.load_cell_noise_n",
                "N",
                "Load cell noise, standard deviation",
                b.load_cell_noise_n,
            ));
        }
        v
    }

    fn run_external(&self, port: &mut dyn Port, keep_trace: bool) -> Result<RunOutput> {
        let remote = Remote::new(port, OUTPUTS.len(), vec![0.0], read, command);
        self.run_controlled(remote, keep_trace, None, false)
            .map(|(out, _)| out)
    }
}
