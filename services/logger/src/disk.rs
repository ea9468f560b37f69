//! The log's disk side, on a thread of its own.
//!
//! A `write` into the page cache blocks when the kernel throttles dirty pages, and an `fsync`
//! waits for the disk: with another process writing (a build, a copy), either held the drain loop
//! for seconds, and the subscribers' 4096-sample buffers overflowed (measured: 63 000 samples lost
//! per topic in a lockstep run beside a `dd ... conv=fsync` loop). The drain loop now only hands
//! records over; this thread writes them and syncs every `flush_interval`. What the disk has not
//! taken yet waits in memory (about 1 MB per second of a 1 kHz run), so a slow disk delays the
//! file, not the samples.

use std::sync::mpsc::{channel, Receiver, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use pneuservo_runlog::{LogError, LogWriter, Record};

/// Records go to the thread in batches (one per drain of the subscribers), not one by one.
#[derive(Debug)]
pub struct DiskWriter {
    batch: Vec<Record>,
    to_disk: Option<Sender<Vec<Record>>>,
    thread: Option<JoinHandle<Result<(), LogError>>>,
    records: u64,
    /// The log's path, for the errors of a thread that is gone.
    path: String,
}

impl DiskWriter {
    pub fn spawn(log: LogWriter, flush_interval: Duration) -> std::io::Result<DiskWriter> {
        let (to_disk, batches) = channel();
        let path = log.path().to_string();
        let thread = std::thread::Builder::new().name("log-disk".into()).spawn(move || write_batches(log, &batches, flush_interval))?;
        Ok(DiskWriter { batch: Vec::with_capacity(4096), to_disk: Some(to_disk), thread: Some(thread), records: 0, path })
    }

    pub fn push(&mut self, record: Record) {
        self.batch.push(record);
        self.records += 1;
    }

    /// Records handed over so far.
    pub fn records(&self) -> u64 {
        self.records
    }

    /// Hands the batch to the disk thread; the disk's error if that thread has stopped on one.
    pub fn send(&mut self) -> Result<(), LogError> {
        if self.batch.is_empty() {
            return Ok(());
        }
        let batch = std::mem::replace(&mut self.batch, Vec::with_capacity(4096));
        let sent = self.to_disk.as_ref().is_some_and(|tx| tx.send(batch).is_ok());
        if sent {
            Ok(())
        } else {
            self.join()
        }
    }

    /// Writes what is left, syncs and waits for the thread.
    pub fn finish(mut self) -> Result<(), LogError> {
        self.send()?;
        self.join()
    }

    fn join(&mut self) -> Result<(), LogError> {
        self.to_disk = None;
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(LogError::Io { path: self.path.clone(), source: std::io::Error::other("the log's writer thread panicked") }),
            None => Err(LogError::Io { path: self.path.clone(), source: std::io::Error::other("the log's writer thread has already stopped") }),
        }
    }
}

fn write_batches(mut log: LogWriter, batches: &Receiver<Vec<Record>>, flush_interval: Duration) -> Result<(), LogError> {
    let mut last_sync = Instant::now();
    // Ends when the drain loop drops its sender, after the last batch.
    while let Ok(batch) = batches.recv() {
        for record in &batch {
            log.write(record)?;
        }
        if last_sync.elapsed() >= flush_interval {
            log.sync()?;
            last_sync = Instant::now();
        }
    }
    log.sync()
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneuservo_runlog::{Log, LogHeader, TrajectoryRecord};

    #[test]
    fn every_record_handed_over_is_in_the_file_in_order() {
        let dir = std::env::temp_dir().join(format!("pneuservo-disk-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&dir);
        let path = dir.join("run.pnlog");
        let _ = std::fs::remove_file(&path);
        let header = LogHeader { format_version: pneuservo_runlog::FORMAT_VERSION, created_unix_ms: 0, domain: "t".into(), config_toml: String::new(), writer: "test".into(), design: None };
        let mut disk = DiskWriter::spawn(LogWriter::create(&path, &header).expect("create"), Duration::ZERO).expect("spawn");
        for k in 0..10_000u32 {
            disk.push(Record::Trajectory(TrajectoryRecord { generation: 1, start_seq: u64::from(k), spec: "step:0.1".into() }));
            if k % 97 == 0 {
                disk.send().expect("send");
            }
        }
        assert_eq!(disk.records(), 10_000);
        disk.finish().expect("finish");
        let log = Log::read(&path).expect("read");
        let starts: Vec<u64> = log.records.iter().filter_map(|r| if let Record::Trajectory(t) = r { Some(t.start_seq) } else { None }).collect();
        assert_eq!(starts, (0..10_000).collect::<Vec<u64>>());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
