//! The prepass's paths kept for the first storing pass: the storing pass starts again at
//! path 0 and its first paths are the prepass's, which (paths being pure functions of their
//! index) deposit exactly what they deposited then. Keeping those deposits, within a memory
//! budget, spares tracing them twice; a path that was not kept is traced again, so what is
//! kept changes only the time, never a photon.

use super::trace::{Deposit, PathEnd};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Most bytes of deposits kept (about 330k deposits); chunks beyond it are traced again.
pub const REPLAY_BUDGET_BYTES: usize = 32 << 20;

/// The deposits and ends of paths `lo..lo + ends.len()`.
pub struct RecordedChunk {
    lo: u64,
    deposits: Vec<Deposit>,
    /// Per path: the end of its deposits in `deposits`, and how it ended.
    ends: Vec<(u32, PathEnd)>,
}

impl RecordedChunk {
    /// An empty record starting at path `lo`.
    pub fn new(lo: u64) -> RecordedChunk {
        RecordedChunk {
            lo,
            deposits: Vec::new(),
            ends: Vec::new(),
        }
    }

    /// Adds a deposit of the path being recorded.
    pub fn deposit(&mut self, d: Deposit) {
        self.deposits.push(d);
    }

    /// Ends the path being recorded (paths are recorded in index order from `lo`).
    pub fn end_path(&mut self, end: PathEnd) {
        let n = u32::try_from(self.deposits.len()).unwrap_or(u32::MAX);
        self.ends.push((n, end));
    }

    fn bytes(&self) -> usize {
        self.deposits.len() * std::mem::size_of::<Deposit>()
            + self.ends.len() * std::mem::size_of::<(u32, PathEnd)>()
    }

    fn hi(&self) -> u64 {
        self.lo + self.ends.len() as u64
    }
}

/// Recorded prepass chunks, filled by the prepass workers and then read by the storing pass.
#[derive(Default)]
pub struct Recorded {
    chunks: Mutex<Vec<RecordedChunk>>,
    used: AtomicUsize,
    /// Sorted by `lo` once the prepass is done.
    sorted: Vec<RecordedChunk>,
    /// No path at or beyond this was recorded.
    end: u64,
}

impl Recorded {
    /// Keeps `chunk` when it fits in the budget (a worker's call; any order).
    pub fn offer(&self, chunk: RecordedChunk) {
        let bytes = chunk.bytes();
        let fits = self
            .used
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |u| {
                (u + bytes <= REPLAY_BUDGET_BYTES).then_some(u + bytes)
            })
            .is_ok();
        if fits {
            let mut chunks = self.chunks.lock().unwrap_or_else(|e| e.into_inner());
            chunks.push(chunk);
        }
    }

    /// Ends the recording: chunks are looked up by path index from now on.
    pub fn seal(&mut self) {
        let mut chunks = std::mem::take(self.chunks.get_mut().unwrap_or_else(|e| e.into_inner()));
        chunks.append(&mut self.sorted);
        chunks.sort_unstable_by_key(|c| c.lo);
        self.end = chunks.iter().map(RecordedChunk::hi).max().unwrap_or(0);
        self.sorted = chunks;
    }

    /// No path at or beyond this index was recorded.
    pub fn end(&self) -> u64 {
        self.end
    }

    /// Paths recorded in all.
    pub fn paths(&self) -> u64 {
        self.sorted.iter().map(|c| c.ends.len() as u64).sum()
    }

    /// Hands path `index`'s recorded deposits to `deposit` and returns how it ended, or
    /// `None` when the path was not recorded (trace it).
    pub fn replay(&self, index: u64, deposit: &mut impl FnMut(Deposit)) -> Option<PathEnd> {
        if index >= self.end {
            return None;
        }
        let k = self
            .sorted
            .partition_point(|c| c.lo <= index)
            .checked_sub(1)?;
        let c = &self.sorted[k];
        if index >= c.hi() {
            return None;
        }
        let i = (index - c.lo) as usize;
        let start = if i == 0 { 0 } else { c.ends[i - 1].0 as usize };
        let (end, how) = c.ends[i];
        for d in &c.deposits[start..end as usize] {
            deposit(*d);
        }
        Some(how)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::MaterialRef;
    use crate::material::Rgb;
    use crate::photon::Slot;
    use glam::DVec3;

    fn dep(x: f64) -> Deposit {
        Deposit {
            slot: Slot::Global,
            pos: DVec3::new(x, 0.0, 0.0),
            normal: DVec3::Z,
            flux: Rgb::WHITE,
            source: 0,
            caustic: false,
            material: MaterialRef::Void,
        }
    }

    #[test]
    fn replays_what_was_recorded_and_nothing_else() {
        let mut rec = Recorded::default();
        // Paths 10..13: path 10 deposits twice, 11 nothing, 12 once.
        let mut c = RecordedChunk::new(10);
        c.deposit(dep(1.0));
        c.deposit(dep(2.0));
        c.end_path(PathEnd::Absorbed);
        c.end_path(PathEnd::Escaped);
        c.deposit(dep(3.0));
        c.end_path(PathEnd::Runaway);
        rec.offer(c);
        let mut later = RecordedChunk::new(20);
        later.end_path(PathEnd::TooFar);
        rec.offer(later);
        rec.seal();
        assert_eq!(rec.paths(), 4);
        let mut got = Vec::new();
        let mut take = |d: Deposit| got.push(d.pos.x);
        assert_eq!(rec.replay(9, &mut take), None);
        assert_eq!(rec.replay(10, &mut take), Some(PathEnd::Absorbed));
        assert_eq!(rec.replay(11, &mut take), Some(PathEnd::Escaped));
        assert_eq!(rec.replay(12, &mut take), Some(PathEnd::Runaway));
        assert_eq!(rec.replay(13, &mut take), None);
        assert_eq!(rec.replay(20, &mut take), Some(PathEnd::TooFar));
        assert_eq!(rec.replay(21, &mut take), None);
        assert_eq!(got, vec![1.0, 2.0, 3.0]);
    }

    #[test]
    fn chunks_beyond_the_budget_are_not_kept() {
        let mut rec = Recorded::default();
        let per = std::mem::size_of::<Deposit>();
        let mut big = RecordedChunk::new(0);
        for _ in 0..REPLAY_BUDGET_BYTES / per + 1 {
            big.deposit(dep(0.0));
        }
        big.end_path(PathEnd::Absorbed);
        rec.offer(big);
        let mut small = RecordedChunk::new(5);
        small.end_path(PathEnd::Escaped);
        rec.offer(small);
        rec.seal();
        assert_eq!(rec.replay(0, &mut |_| {}), None);
        assert_eq!(rec.replay(5, &mut |_| {}), Some(PathEnd::Escaped));
    }
}
