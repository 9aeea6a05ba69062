//! Where the denoiser keeps the IMFs of a decomposition: in memory, or, past a
//! budget, in an anonymous temporary file.
//!
//! A decomposition of N samples holds about log2(N) + 1 IMFs of N values each:
//! 1.8 GB for 1e7 samples. [`ImfStore::push`] keeps IMFs in memory until the
//! budget (bytes) is reached, and writes the later ones to a file made by
//! `tempfile::tempfile` in the system's temporary directory (`TMPDIR` on Unix),
//! which has no name and is removed by the system when the store is dropped or
//! the process ends, however it ends. Reading an IMF back
//! ([`ImfStore::for_each`], [`ImfStore::get`]) gives the same bits that were
//! written (little-endian f64). Cost: O(N) per IMF written or read; memory:
//! the budget plus one IMF of buffer while reading.

use std::borrow::Cow;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::sync::Mutex;

use super::DecompositionStop;
use super::ImfDiagnostics;
use crate::error::Error;

/// The IMFs of one decomposition, IMF_1 first, each of length `n`.
#[derive(Debug)]
pub struct ImfStore {
    n: usize,
    budget: usize,
    memory: Vec<Vec<f64>>,
    /// The file and the number of IMFs in it (they follow those in memory).
    file: Option<Mutex<File>>,
    on_disk: usize,
}

/// A decomposition whose IMFs are in an [`ImfStore`].
#[derive(Debug)]
pub struct StoredDecomposition {
    pub imfs: ImfStore,
    pub residue: Vec<f64>,
    pub diagnostics: Vec<ImfDiagnostics>,
    pub stop: DecompositionStop,
}

impl StoredDecomposition {
    /// Number of IMFs.
    pub fn n_imfs(&self) -> usize {
        self.imfs.len()
    }
}

fn io_error(what: &str, e: std::io::Error) -> Error {
    Error::TempFile(format!("{what}: {e}"))
}

/// Values converted per write or read call.
const CHUNK: usize = 8192;

impl ImfStore {
    /// An empty store for IMFs of `n` samples keeping at most `budget` bytes
    /// of them in memory (`usize::MAX`: all).
    pub fn new(n: usize, budget: usize) -> Self {
        ImfStore {
            n,
            budget,
            memory: Vec::new(),
            file: None,
            on_disk: 0,
        }
    }

    /// Number of IMFs.
    pub fn len(&self) -> usize {
        self.memory.len() + self.on_disk
    }

    /// Whether there is no IMF.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether some IMFs are in the temporary file.
    pub fn spilled(&self) -> bool {
        self.on_disk > 0
    }

    /// Appends an IMF; errors only when the temporary file cannot be made or
    /// written (a full disk, say), naming the cause.
    pub fn push(&mut self, imf: &[f64]) -> Result<(), Error> {
        assert_eq!(imf.len(), self.n, "IMF length");
        let bytes = 8 * self.n;
        let in_memory = 8 * self.n * self.memory.len();
        if self.on_disk == 0 && in_memory.saturating_add(bytes) <= self.budget {
            self.memory.push(imf.to_vec());
            return Ok(());
        }
        if self.file.is_none() {
            let f = tempfile::tempfile()
                .map_err(|e| io_error("cannot create the temporary IMF file", e))?;
            self.file = Some(Mutex::new(f));
        }
        self.write_at(self.on_disk, imf)?;
        self.on_disk += 1;
        Ok(())
    }

    /// Calls `f` on IMF `i` (0-based) and keeps what it leaves there: in
    /// place in memory, or read from the file, changed and written back.
    pub fn modify<R>(&mut self, i: usize, f: impl FnOnce(&mut [f64]) -> R) -> Result<R, Error> {
        assert!(i < self.len(), "IMF index {i} of {}", self.len());
        if i < self.memory.len() {
            return Ok(f(&mut self.memory[i]));
        }
        let k = i - self.memory.len();
        let mut v = vec![0.0; self.n];
        self.read_into(k, &mut v)?;
        let r = f(&mut v);
        self.write_at(k, &v)?;
        Ok(r)
    }

    /// Writes `imf` as the file's IMF `k`.
    fn write_at(&self, k: usize, imf: &[f64]) -> Result<(), Error> {
        let mut guard = self
            .file
            .as_ref()
            .expect("the file exists once an IMF is on disk")
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        let f: &mut File = &mut guard;
        f.seek(SeekFrom::Start((8 * self.n * k) as u64))
            .map_err(|e| io_error("cannot write the temporary IMF file", e))?;
        let mut w = BufWriter::with_capacity(8 * CHUNK, f);
        for v in imf {
            w.write_all(&v.to_le_bytes())
                .map_err(|e| io_error("cannot write the temporary IMF file", e))?;
        }
        w.flush()
            .map_err(|e| io_error("cannot write the temporary IMF file", e))
    }

    /// IMF `i` (0-based), borrowed from memory or read from the file.
    pub fn get(&self, i: usize) -> Result<Cow<'_, [f64]>, Error> {
        assert!(i < self.len(), "IMF index {i} of {}", self.len());
        if i < self.memory.len() {
            return Ok(Cow::Borrowed(&self.memory[i]));
        }
        let mut out = vec![0.0; self.n];
        self.read_into(i - self.memory.len(), &mut out)?;
        Ok(Cow::Owned(out))
    }

    fn read_into(&self, k: usize, out: &mut [f64]) -> Result<(), Error> {
        self.read_at(k, 0, out)
    }

    /// Values from `start` of the `k`-th IMF in the file into `out`.
    fn read_at(&self, k: usize, start: usize, out: &mut [f64]) -> Result<(), Error> {
        let mut guard = self
            .file
            .as_ref()
            .expect("IMFs on disk have a file")
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        let f: &mut File = &mut guard;
        let err = |e| io_error("cannot read the temporary IMF file", e);
        f.seek(SeekFrom::Start((8 * (self.n * k + start)) as u64))
            .map_err(err)?;
        let mut buf = vec![0u8; 8 * CHUNK];
        for part in out.chunks_mut(CHUNK) {
            let b = &mut buf[..8 * part.len()];
            f.read_exact(b).map_err(err)?;
            for (v, c) in part.iter_mut().zip(b.chunks_exact(8)) {
                *v = f64::from_le_bytes(c.try_into().expect("8 bytes"));
            }
        }
        Ok(())
    }

    /// Values `start..start + out.len()` of IMF `i` (0-based) into `out`.
    pub fn read(&self, i: usize, start: usize, out: &mut [f64]) -> Result<(), Error> {
        assert!(i < self.len() && start + out.len() <= self.n, "IMF range");
        if i < self.memory.len() {
            out.copy_from_slice(&self.memory[i][start..start + out.len()]);
            return Ok(());
        }
        self.read_at(i - self.memory.len(), start, out)
    }

    /// Calls `f(i, imf)` for every IMF in order, reading those on disk into
    /// one reused buffer.
    pub fn for_each(&self, mut f: impl FnMut(usize, &[f64])) -> Result<(), Error> {
        for (i, imf) in self.memory.iter().enumerate() {
            f(i, imf);
        }
        if self.on_disk > 0 {
            let mut buf = vec![0.0; self.n];
            for k in 0..self.on_disk {
                self.read_into(k, &mut buf)?;
                f(self.memory.len() + k, &buf);
            }
        }
        Ok(())
    }

    /// All IMFs in memory.
    pub fn into_vecs(self) -> Result<Vec<Vec<f64>>, Error> {
        let mut out = Vec::with_capacity(self.len());
        self.for_each(|_, imf| out.push(imf.to_vec()))?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(n: usize, k: usize) -> Vec<f64> {
        // Values whose bits matter: irrational-looking, negative, subnormal, huge.
        (0..n)
            .map(|i| match i % 5 {
                0 => ((i * 7 + k) as f64).sin() / 3.0,
                1 => -1e300 * (k + 1) as f64,
                2 => 5e-324 * (i + 1) as f64,
                3 => f64::MIN_POSITIVE / (k + 2) as f64,
                _ => (i as f64).sqrt() - k as f64,
            })
            .collect()
    }

    #[test]
    fn spilled_imfs_read_back_bit_for_bit() {
        let n = 3 * CHUNK + 11;
        // Room for two IMFs in memory; the other three go to the file.
        let mut s = ImfStore::new(n, 2 * 8 * n + 7);
        let imfs: Vec<Vec<f64>> = (0..5).map(|k| series(n, k)).collect();
        for imf in &imfs {
            s.push(imf).unwrap();
        }
        assert!(s.spilled());
        assert_eq!(s.len(), 5);
        let mut seen = 0;
        s.for_each(|i, v| {
            let a: Vec<u64> = v.iter().map(|x| x.to_bits()).collect();
            let b: Vec<u64> = imfs[i].iter().map(|x| x.to_bits()).collect();
            assert_eq!(a, b, "IMF {i}");
            seen += 1;
        })
        .unwrap();
        assert_eq!(seen, 5);
        assert_eq!(&*s.get(3).unwrap(), &imfs[3][..]);
        for i in [1, 4] {
            let mut part = vec![0.0; CHUNK + 5];
            s.read(i, 17, &mut part).unwrap();
            assert_eq!(part, imfs[i][17..17 + CHUNK + 5]);
        }
        assert!(matches!(s.get(1).unwrap(), Cow::Borrowed(_)));
        assert_eq!(s.into_vecs().unwrap(), imfs);
    }

    /// A modified IMF reads back as modified, in memory and on disk; its
    /// neighbours are untouched.
    #[test]
    fn modified_imfs_read_back_as_modified() {
        let n = CHUNK + 3;
        let mut s = ImfStore::new(n, 8 * n);
        let imfs: Vec<Vec<f64>> = (0..3).map(|k| series(n, k)).collect();
        for imf in &imfs {
            s.push(imf).unwrap();
        }
        let new: Vec<Vec<f64>> = (0..3).map(|k| series(n, k + 2)).collect();
        // IMF 0 is in memory, IMF 1 on disk.
        s.modify(0, |v| v.copy_from_slice(&new[0])).unwrap();
        let first = s.modify(1, |v| {
            let first = v[0];
            v.copy_from_slice(&new[1]);
            first
        });
        assert_eq!(first.unwrap(), imfs[1][0]);
        assert_eq!(&*s.get(0).unwrap(), &new[0][..]);
        assert_eq!(&*s.get(1).unwrap(), &new[1][..]);
        assert_eq!(&*s.get(2).unwrap(), &imfs[2][..]);
    }

    #[test]
    fn within_budget_nothing_is_written() {
        let mut s = ImfStore::new(10, usize::MAX);
        s.push(&[1.0; 10]).unwrap();
        assert!(!s.spilled() && s.file.is_none());
        let mut z = ImfStore::new(10, 0);
        z.push(&[2.0; 10]).unwrap();
        assert!(z.spilled());
        assert_eq!(z.get(0).unwrap().to_vec(), vec![2.0; 10]);
    }
}
