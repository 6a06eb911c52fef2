//! The CSV body of a plan, for spreadsheets and MATLAB.

use super::Trajectory;
use crate::validation::ShortFloat as Number;

/// A header field: quoted whole when it holds a comma, a quote or a line break (RFC
/// 4180), as URDF joint names may.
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
                write!(out, ",{}", csv_field(&format!("{name}{suffix}")))?;
            }
        }
        out.write_all(b",x,y,z,target_x,target_y,target_z,error,flagged")?;
        if !self.orientation.is_empty() {
            out.write_all(b",qw,qx,qy,qz,orientation_error")?;
        }
        out.write_all(b"\n")?;
        for k in 0..self.len() {
            write!(out, "{}", Number(self.t(k)))?;
            let columns = [
                self.joints(k),
                self.motion_velocities(k),
                self.motion_accelerations(k),
                &self.position[k],
                &self.target[k],
            ];
            for &v in columns.into_iter().flatten() {
                write!(out, ",{}", Number(v))?;
            }
            write!(out, ",{},{}", Number(self.error[k]), self.flagged[k])?;
            if let Some((q, e)) = self.orientation(k) {
                for v in q.into_iter().chain([e]) {
                    write!(out, ",{}", Number(v))?;
                }
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_are_quoted_whole_and_numbers_stay_short_and_exact() {
        assert_eq!(csv_field("lift,z_velocity"), "\"lift,z_velocity\"");
        assert_eq!(csv_field("a1_velocity"), "a1_velocity");
        for (v, shown) in [
            (2.8299e-23, "2.8299e-23"),
            (0.0, "0"),
            (0.25, "0.25"),
            (-3.5e20, "-3.5e20"),
            (1234.5, "1234.5"),
        ] {
            let text = Number(v).to_string();
            assert_eq!(text, shown);
            assert_eq!(text.parse::<f64>(), Ok(v));
        }
    }
}
