//! Appends framed records to a new log file.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::LogError;
use crate::frame::write_frame;
use crate::header::{LogHeader, FORMAT_VERSION, MAGIC};
use crate::record::Record;

#[derive(Debug)]
pub struct LogWriter {
    out: BufWriter<File>,
    path: String,
    scratch: Vec<u8>,
    records: u64,
}

impl LogWriter {
    /// Creates the file (it must not exist) and writes the preamble and the header.
    pub fn create(path: &Path, header: &LogHeader) -> Result<LogWriter, LogError> {
        let p = path.display().to_string();
        let io = |source| LogError::Io { path: p.clone(), source };
        let file = std::fs::OpenOptions::new().write(true).create_new(true).open(path).map_err(io)?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        let bytes = postcard::to_stdvec(header)?;
        out.write_all(MAGIC).map_err(io)?;
        out.write_all(&FORMAT_VERSION.to_le_bytes()).map_err(io)?;
        write_frame(&mut out, &bytes).map_err(io)?;
        out.flush().map_err(io)?;
        Ok(LogWriter { out, path: p, scratch: Vec::with_capacity(512), records: 0 })
    }

    /// The file's path, as errors name it.
    pub fn path(&self) -> &str {
        &self.path
    }

    pub fn write(&mut self, record: &Record) -> Result<(), LogError> {
        self.scratch.clear();
        // The scratch buffer is reused: no allocation per record.
        let payload = postcard::to_extend(record, std::mem::take(&mut self.scratch))?;
        write_frame(&mut self.out, &payload).map_err(|source| LogError::Io { path: self.path.clone(), source })?;
        self.scratch = payload;
        self.records += 1;
        Ok(())
    }

    pub fn records(&self) -> u64 {
        self.records
    }

    /// Hands the buffered records to the OS.
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.out.flush().map_err(|source| LogError::Io { path: self.path.clone(), source })
    }

    /// Flushes and waits until the data is on disk.
    pub fn sync(&mut self) -> Result<(), LogError> {
        self.flush()?;
        self.out.get_ref().sync_data().map_err(|source| LogError::Io { path: self.path.clone(), source })
    }
}
