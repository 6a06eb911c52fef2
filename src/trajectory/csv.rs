//! The CSV body of a plan, for spreadsheets and MATLAB.

use super::Trajectory;

impl Trajectory {
    /// Writes the plan as CSV for spreadsheets and MATLAB: a header row
    /// `t,q1..qn,x,y,z,error`, then one row per sample (s, rad, m). Numbers are written
    /// in Rust's shortest round-trip form, so reading them back gives the same values.
    pub fn write_csv<W: std::io::Write>(&self, mut out: W) -> std::io::Result<()> {
        out.write_all(b"t")?;
        for i in 1..=self.dof {
            write!(out, ",q{i}")?;
        }
        out.write_all(b",x,y,z,error\n")?;
        for k in 0..self.len() {
            write!(out, "{}", self.t(k))?;
            for q in self.joints(k) {
                write!(out, ",{q}")?;
            }
            let [x, y, z] = self.position[k];
            writeln!(out, ",{x},{y},{z},{}", self.error[k])?;
        }
        Ok(())
    }
}
