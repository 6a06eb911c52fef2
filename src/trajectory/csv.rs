//! The CSV body of a plan, for spreadsheets and MATLAB.

use super::Trajectory;

/// A joint name as a CSV header field: quoted when it holds a comma, a quote or a line
/// break (RFC 4180), as URDF names may.
fn csv_field(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_owned()
    }
}

impl Trajectory {
    /// Writes the plan as CSV for spreadsheets and MATLAB: a header row `t`, each
    /// joint's name, `<name>_velocity` and `<name>_acceleration` (the executable
    /// motion's), `x,y,z` (reached), `target_x,target_y,target_z`, `error`, `flagged`,
    /// and, when the path asks an orientation, `qw,qx,qy,qz,orientation_error`; then one
    /// row per sample (s, rad or m, m). Numbers are written in Rust's shortest
    /// round-trip form, so reading them back gives the same values.
    pub fn write_csv<W: std::io::Write>(&self, mut out: W) -> std::io::Result<()> {
        out.write_all(b"t")?;
        for suffix in ["", "_velocity", "_acceleration"] {
            for name in &self.joint_names {
                write!(out, ",{}{suffix}", csv_field(name))?;
            }
        }
        out.write_all(b",x,y,z,target_x,target_y,target_z,error,flagged")?;
        if !self.orientation.is_empty() {
            out.write_all(b",qw,qx,qy,qz,orientation_error")?;
        }
        out.write_all(b"\n")?;
        for k in 0..self.len() {
            write!(out, "{}", self.t(k))?;
            let columns = [
                self.joints(k),
                self.motion_velocities(k),
                self.motion_accelerations(k),
                &self.position[k],
                &self.target[k],
            ];
            for v in columns.into_iter().flatten() {
                write!(out, ",{v}")?;
            }
            write!(out, ",{},{}", self.error[k], self.flagged[k])?;
            if let Some(([w, x, y, z], e)) = self.orientation(k) {
                write!(out, ",{w},{x},{y},{z},{e}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}
