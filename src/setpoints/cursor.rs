//! Produces a stream's setpoints in order: each one the executable motion at its grid
//! time, computed from the motion's state at the sample before it and the same piece the
//! planner built (so a stored plan, a live one and a resumed stream give the same
//! values), then checked by the [`Guard`].

use super::grid::Place;
use super::{Fault, Grid, Guard, Samples, Setpoint};
use crate::motion::{Piece, Pieces, State};

/// Which piece of the motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Sample(usize),
    Stop,
}

/// Produces the setpoints of one stream in order, each one checked.
#[derive(Debug)]
pub struct Cursor {
    grid: Grid,
    guard: Guard,
    next: u64,
    previous: Option<Setpoint>,
    pieces: Pieces,
    current: Option<(Which, Piece)>,
}

impl Cursor {
    /// A cursor at the first setpoint after `after` (all of them when `None`).
    pub fn new(grid: Grid, guard: Guard, after: Option<u64>) -> Self {
        let dof = guard.spec().dof();
        Self {
            grid,
            guard,
            next: after.map_or(0, |a| a + 1),
            previous: None,
            pieces: Pieces::new(dof),
            current: None,
        }
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Sequence number of the next setpoint.
    pub fn next_seq(&self) -> u64 {
        self.next
    }

    /// Whether every setpoint has been produced.
    pub fn is_done(&self) -> bool {
        self.next >= self.grid.len()
    }

    /// Whether `samples` hold what setpoint `seq` needs.
    pub fn is_ready(&self, seq: u64, samples: &impl Samples) -> bool {
        samples.available() >= self.grid.samples_needed(seq)
    }

    /// The next setpoint, checked. Call only when [`Cursor::is_ready`] for it and not
    /// [`Cursor::is_done`]. A fault leaves the cursor where it was: the stream must end.
    pub fn advance(&mut self, samples: &impl Samples) -> Result<Setpoint, Fault> {
        let seq = self.next;
        if self.previous.is_none() && seq > 0 {
            // Resuming: the setpoint before was sent by an earlier connection.
            self.previous = Some(self.setpoint(seq - 1, samples)?);
        }
        let sp = self.setpoint(seq, samples)?;
        let limit = self.limit_in_force(seq, samples);
        let allowance = self
            .previous
            .as_ref()
            .map(|p| self.allowance(p.t, sp.t, samples));
        let previous = self.previous.as_ref().zip(allowance.as_deref());
        self.guard.check(&sp, limit, previous)?;
        self.previous = Some(sp.clone());
        self.next += 1;
        Ok(sp)
    }

    /// The motion at setpoint `seq`; the final setpoint is its rest state.
    fn setpoint(&mut self, seq: u64, samples: &impl Samples) -> Result<Setpoint, Fault> {
        let not_ready = || Fault {
            seq,
            detail: format!("setpoint {seq}: the motion is not known there yet"),
        };
        let spec = samples.spec();
        let state = match self.grid.place(seq) {
            Place::Sample(k) => samples.state(k).ok_or_else(not_ready)?,
            Place::Piece(k, offset) => {
                let piece = self
                    .piece(Which::Sample(k), samples)
                    .ok_or_else(not_ready)?;
                let mut out = State::rest(&vec![0.0; spec.dof()]);
                piece.at(offset, &mut out);
                out
            }
            Place::Stop(offset) => {
                let piece = self.piece(Which::Stop, samples).ok_or_else(not_ready)?;
                let mut out = State::rest(&vec![0.0; spec.dof()]);
                piece.at(offset, &mut out);
                out
            }
        };
        let state = if seq == self.grid.last_seq() {
            State::rest(&state.q)
        } else {
            state
        };
        Ok(Setpoint {
            seq,
            t: self.grid.time(seq),
            joints: state.q,
            velocities: state.v,
            accelerations: state.a,
        })
    }

    /// The piece `which`, made once and kept while the stream is in it.
    fn piece(&mut self, which: Which, samples: &impl Samples) -> Option<&mut Piece> {
        if self.current.as_ref().is_none_or(|(w, _)| *w != which) {
            let spec = samples.spec();
            let piece = match which {
                Which::Sample(k) => {
                    let from = samples.state(k)?;
                    self.pieces.sample_piece(spec, samples, k, &from)
                }
                Which::Stop => {
                    let from = samples.state(spec.samples - 1)?;
                    self.pieces.stop_piece(spec, samples, &from)
                }
            };
            self.current = Some((which, piece));
        }
        self.current.as_mut().map(|(_, p)| p)
    }

    /// The velocity limit in force at setpoint `seq`: that of the step it lies in (the
    /// last step's from the plan's end on). On a sample the motion's velocity is within
    /// the limits of both steps around it; the one into the sample is checked, which is
    /// known as soon as the sample is.
    fn limit_in_force<'a>(&self, seq: u64, samples: &'a impl Samples) -> &'a [f64] {
        let last = samples.spec().samples - 1;
        match self.grid.place(seq) {
            Place::Piece(k, _) => samples.velocity_limit(k + 1),
            Place::Sample(k) => samples.velocity_limit(k),
            Place::Stop(_) => samples.velocity_limit(last),
        }
    }

    /// The integral of the velocity limit in force from `a` to `b` seconds, per joint:
    /// the most any joint may move between two setpoints.
    fn allowance(&self, a: f64, b: f64, samples: &impl Samples) -> Vec<f64> {
        let spec = samples.spec();
        let (ts, last) = (spec.sample_interval, spec.samples - 1);
        let mut out = vec![0.0; spec.dof()];
        let mut add = |from: f64, to: f64, limit: &[f64]| {
            let overlap = (b.min(to) - a.max(from)).max(0.0);
            if overlap > 0.0 {
                for (o, l) in out.iter_mut().zip(limit) {
                    *o += overlap * l;
                }
            }
        };
        let first = ((a / ts).floor().max(0.0) as usize).min(last);
        let through = ((b / ts).ceil().max(0.0) as usize).min(last);
        for k in first..through {
            add(
                k as f64 * ts,
                (k + 1) as f64 * ts,
                samples.velocity_limit(k + 1),
            );
        }
        // Past the plan's end (the stop) the last step's limit holds; the samples are all
        // in by then, and only then may the last one be read.
        if b > last as f64 * ts {
            add(
                last as f64 * ts,
                f64::INFINITY,
                samples.velocity_limit(last),
            );
        }
        out
    }
}
