//! Reading a recording (MCAP or the earlier bincode format, told by the magic) the way every
//! `deform` subcommand does: entries beyond the wire's
//! capacities are skipped and counted, a file cut inside an entry (SIGKILL, full disk) or
//! damaged mid-way yields every complete entry before the cut (an MCAP chunk that fails its
//! CRC is skipped and the read goes on after it), and each of these is reported once on
//! stderr (`report`).
use std::io::BufReader;
use std::path::{Path, PathBuf};

use anyhow::Result;
use shm_protocol::record::{RecordEntry, RecordHeader, RecordReadError, RecordReader};

use super::InputError;

/// A recording being read (module docs).
pub struct Recording {
    reader: RecordReader<BufReader<std::fs::File>>,
    path: PathBuf,
    invalid: u64,
    first_invalid: Option<String>,
    damaged_records: u64,
    first_damaged: Option<String>,
    damage: Option<String>,
}

impl Recording {
    /// Opens `path` and checks its header.
    ///
    /// # Errors
    ///
    /// Not a recording, another schema or protocol, unreadable (input errors, exit 2).
    pub fn open(path: &Path) -> Result<Self> {
        let reader =
            RecordReader::open(path).map_err(|e| InputError(format!("{}: {e}", path.display())))?;
        Ok(Self {
            reader,
            path: path.to_owned(),
            invalid: 0,
            first_invalid: None,
            damaged_records: 0,
            first_damaged: None,
            damage: None,
        })
    }

    /// The recording's header.
    pub fn header(&self) -> &RecordHeader {
        self.reader.header()
    }

    /// The reader (format, channels, attachments, truncation).
    pub fn reader(&self) -> &RecordReader<BufReader<std::fs::File>> {
        &self.reader
    }

    /// Entries skipped as invalid so far.
    pub fn invalid(&self) -> u64 {
        self.invalid
    }

    /// The damage that ended the read, if any.
    pub fn damage(&self) -> Option<&str> {
        self.damage.as_deref()
    }

    /// The next valid entry; `None` at the end of the file, at a cut or at damage.
    ///
    /// # Errors
    ///
    /// None today (every read problem ends the usable part and is reported by
    /// [`report`](Self::report)); the `Result` keeps the callers' `?`.
    pub fn next(&mut self) -> Result<Option<RecordEntry>> {
        loop {
            match self.reader.next_entry() {
                Ok(e) => return Ok(e),
                Err(e @ RecordReadError::Invalid { .. }) => {
                    self.invalid += 1;
                    if self.first_invalid.is_none() {
                        self.first_invalid = Some(e.to_string());
                    }
                }
                Err(e @ RecordReadError::DamagedRecord { .. }) => {
                    self.damaged_records += 1;
                    if self.first_damaged.is_none() {
                        self.first_damaged = Some(e.to_string());
                    }
                }
                Err(e) => {
                    self.damage = Some(e.to_string());
                    return Ok(None);
                }
            }
        }
    }

    /// Prints, once per kind, what was skipped or cut (call after the last [`next`](Self::next)).
    pub fn report(&self, command: &str) {
        let file = self.path.display();
        if let Some(t) = self.reader.truncation() {
            eprintln!("deform {command}: {file}: {t}");
        }
        if let Some(d) = &self.damage {
            eprintln!(
                "deform {command}: {file}: {d}; the {} entries before it are used",
                self.reader.entries_read()
            );
        }
        if let Some(first) = &self.first_damaged {
            eprintln!(
                "deform {command}: {file}: skipped {} damaged chunk{} and read on (first: {first})",
                self.damaged_records,
                if self.damaged_records == 1 { "" } else { "s" }
            );
        }
        if let Some(first) = &self.first_invalid {
            eprintln!(
                "deform {command}: {file}: skipped {} invalid entr{} (first: {first})",
                self.invalid,
                if self.invalid == 1 { "y" } else { "ies" }
            );
        }
    }
}
