//! Kept cycles, column-wise: what one batch sends, one chunk (`send_columns`) per series.
//!
//! A batch is filled, then sealed and queued; the [`crate::Recorder`] sends a sealed batch either
//! at once or, live, a few series at a time in the loop's idle time ([`BatchQueue::front`] keeps
//! the position of the next series).

use std::collections::VecDeque;

use rerun::log::TimeColumn;

use crate::series::SERIES_COUNT;

#[derive(Debug)]
pub struct Batch {
    /// `t_ns` of every kept cycle.
    pub times: Vec<i64>,
    /// `seq` of every kept cycle.
    pub seqs: Vec<i64>,
    /// One column per entry of [`crate::SERIES`], NaN where a cycle has no value.
    pub values: Vec<Vec<f64>>,
    /// Index of the next series to send.
    pub next_series: usize,
    /// The `cycle_time` and `seq` columns of all cycles, built once for the series that have a
    /// value in every cycle.
    pub full_timelines: Option<(TimeColumn, TimeColumn)>,
}

impl Batch {
    pub fn with_capacity(cycles: usize) -> Batch {
        Batch {
            times: Vec::with_capacity(cycles),
            seqs: Vec::with_capacity(cycles),
            values: (0..SERIES_COUNT).map(|_| Vec::with_capacity(cycles)).collect(),
            next_series: 0,
            full_timelines: None,
        }
    }

    /// Cycles in the batch.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    pub fn clear(&mut self) {
        self.times.clear();
        self.seqs.clear();
        for column in &mut self.values {
            column.clear();
        }
        self.next_series = 0;
        self.full_timelines = None;
    }

    /// Every series has been sent.
    pub fn done(&self) -> bool {
        self.next_series >= self.values.len()
    }
}

/// Sealed batches waiting to be sent, oldest first, and emptied ones kept for reuse (no
/// allocation per batch).
#[derive(Debug)]
pub struct BatchQueue {
    sealed: VecDeque<Batch>,
    spare: Vec<Batch>,
    capacity: usize,
    max_sealed: usize,
}

impl BatchQueue {
    /// Batches of `capacity` cycles; at most `max_sealed` wait (then the oldest is dropped).
    pub fn new(capacity: usize, max_sealed: usize) -> BatchQueue {
        BatchQueue { sealed: VecDeque::new(), spare: Vec::new(), capacity, max_sealed: max_sealed.max(1) }
    }

    /// An empty batch (a reused one if there is one).
    pub fn fresh(&mut self) -> Batch {
        self.spare.pop().unwrap_or_else(|| Batch::with_capacity(self.capacity))
    }

    /// Queues `batch`; returns the cycles of the oldest batch if it had to be dropped to keep at
    /// most `max_sealed` waiting.
    pub fn seal(&mut self, batch: Batch) -> u64 {
        self.sealed.push_back(batch);
        let mut dropped = 0;
        while self.sealed.len() > self.max_sealed {
            if let Some(oldest) = self.sealed.pop_front() {
                dropped += oldest.len() as u64;
                self.recycle(oldest);
            }
        }
        dropped
    }

    /// The batch being sent.
    pub fn front(&mut self) -> Option<&mut Batch> {
        self.sealed.front_mut()
    }

    /// Takes the sent front batch off the queue.
    pub fn pop_sent(&mut self) {
        if let Some(batch) = self.sealed.pop_front() {
            self.recycle(batch);
        }
    }

    /// Throws `batch` away unsent (kept for reuse).
    pub fn discard(&mut self, batch: Batch) {
        self.recycle(batch);
    }

    fn recycle(&mut self, mut batch: Batch) {
        batch.clear();
        if self.spare.len() < 2 {
            self.spare.push(batch);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.sealed.is_empty()
    }

    /// Cycles sealed and not completely sent.
    pub fn cycles(&self) -> usize {
        self.sealed.iter().map(Batch::len).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn batch_of(queue: &mut BatchQueue, cycles: i64) -> Batch {
        let mut b = queue.fresh();
        for k in 0..cycles {
            b.times.push(k);
            b.seqs.push(k);
            for column in &mut b.values {
                column.push(k as f64);
            }
        }
        b
    }

    #[test]
    fn oldest_batch_is_dropped_beyond_the_limit() {
        let mut q = BatchQueue::new(4, 2);
        let a = batch_of(&mut q, 3);
        assert_eq!(q.seal(a), 0);
        let b = batch_of(&mut q, 4);
        assert_eq!(q.seal(b), 0);
        let c = batch_of(&mut q, 2);
        assert_eq!(q.seal(c), 3, "the 3-cycle batch goes");
        assert_eq!(q.cycles(), 6);
        assert_eq!(q.front().map(|b| b.len()), Some(4));
    }

    #[test]
    fn sent_batches_are_reused_empty() {
        let mut q = BatchQueue::new(4, 8);
        let a = batch_of(&mut q, 4);
        q.seal(a);
        if let Some(front) = q.front() {
            front.next_series = SERIES_COUNT;
            assert!(front.done());
        }
        q.pop_sent();
        assert!(q.is_empty());
        let again = q.fresh();
        assert!(again.is_empty() && again.next_series == 0 && again.values.len() == SERIES_COUNT);
    }
}
