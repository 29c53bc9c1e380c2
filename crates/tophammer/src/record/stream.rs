//! Streaming writers of one group and the assembly of its binary files at finish.
//!
//! While running, a group `g` writes `g.csv` (if enabled) and one raw little-endian `f64` file
//! per column under `.raw/g/` (`0.f64` is time, `k.f64` is channel k), whatever the formats. At finish the raw columns
//! are copied into `g.npz` (stored, not compressed, zip64 when large) and `g.mat` (MATLAB level 5,
//! written here element by element), then `.raw/` is removed. Memory stays flat at finish too:
//! every column is streamed through a fixed buffer.

use super::{Group, OutputFormats};
use crate::error::SimError;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// Buffer of each writer \[bytes\]: large enough that a row costs a memcpy, small enough that
/// hundreds of channels stay well under 100 MB.
const BUFFER_BYTES: usize = 64 * 1024;

/// Folder of the raw column files, relative to the results folder.
pub(crate) const RAW_DIR: &str = ".raw";

pub(crate) fn io_err(path: &Path, source: std::io::Error) -> SimError {
    SimError::Output {
        path: path.to_path_buf(),
        source,
    }
}

/// Open writers of one group.
#[derive(Debug)]
pub(crate) struct GroupStream {
    csv: Option<(PathBuf, BufWriter<File>)>,
    /// Raw column files, time first.
    raw: Vec<(PathBuf, BufWriter<File>)>,
}

pub(crate) fn raw_path(dir: &Path, group: &str, column: usize) -> PathBuf {
    dir.join(RAW_DIR).join(group).join(format!("{column}.f64"))
}

fn create(path: PathBuf) -> Result<(PathBuf, BufWriter<File>), SimError> {
    let file = File::create(&path).map_err(|e| io_err(&path, e))?;
    Ok((path, BufWriter::with_capacity(BUFFER_BYTES, file)))
}

impl GroupStream {
    /// Creates the group's CSV (with its header line) and raw column files.
    pub(crate) fn open(dir: &Path, formats: &OutputFormats, g: &Group) -> Result<Self, SimError> {
        let csv = if formats.csv {
            let (path, mut w) = create(dir.join(format!("{}.csv", g.name)))?;
            let mut header = String::from("t [s]");
            for c in &g.channels {
                header.push_str(&format!(",{} [{}]", c.name, c.unit));
            }
            header.push('\n');
            w.write_all(header.as_bytes())
                .map_err(|e| io_err(&path, e))?;
            Some((path, w))
        } else {
            None
        };
        // The raw columns are written whatever the formats: `.npz` and `.mat` are assembled from
        // them, and `ResultsDir::finish_with` reads them (plots) before they are removed.
        let raw_dir = dir.join(RAW_DIR).join(&g.name);
        std::fs::create_dir_all(&raw_dir).map_err(|e| io_err(&raw_dir, e))?;
        let raw = (0..=g.channels.len())
            .map(|k| create(raw_path(dir, &g.name, k)))
            .collect::<Result<_, _>>()?;
        Ok(Self { csv, raw })
    }

    /// Appends one row. No allocation: the numbers are formatted straight into the buffer.
    #[inline]
    pub(crate) fn write_row(&mut self, t: f64, values: &[f64]) -> Result<(), SimError> {
        if let Some((path, w)) = &mut self.csv {
            // `{:?}` prints the shortest text that parses back to the same f64 (exponent form
            // for very small or large magnitudes).
            let r = (|| {
                write!(w, "{t:?}")?;
                for v in values {
                    write!(w, ",{v:?}")?;
                }
                w.write_all(b"\n")
            })();
            r.map_err(|e| io_err(path, e))?;
        }
        let (path, w) = &mut self.raw[0];
        w.write_all(&t.to_le_bytes()).map_err(|e| io_err(path, e))?;
        for ((path, w), v) in self.raw[1..].iter_mut().zip(values) {
            w.write_all(&v.to_le_bytes()).map_err(|e| io_err(path, e))?;
        }
        Ok(())
    }

    /// Flushes and closes every file, reporting the first error.
    pub(crate) fn close(self) -> Result<(), SimError> {
        for (path, w) in self.csv.into_iter().chain(self.raw) {
            let file = w.into_inner().map_err(|e| io_err(&path, e.into_error()))?;
            file.sync_all().map_err(|e| io_err(&path, e))?;
        }
        Ok(())
    }
}

/// Opens raw column `column` of group `group`, checking that it holds `n` values.
fn open_raw(dir: &Path, group: &str, column: usize, n: u64) -> Result<(PathBuf, File), SimError> {
    let path = raw_path(dir, group, column);
    let file = File::open(&path).map_err(|e| io_err(&path, e))?;
    let len = file.metadata().map_err(|e| io_err(&path, e))?.len();
    if len != 8 * n {
        return Err(io_err(
            &path,
            std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "raw column holds {len} bytes, expected {} ({n} samples)",
                    8 * n
                ),
            ),
        ));
    }
    Ok((path, file))
}

/// Copies the bytes of raw column `column` of group `group` (n values) to `out`, whose write
/// errors are reported against `out_path`.
fn copy_raw(
    dir: &Path,
    group: &str,
    column: usize,
    n: u64,
    out: &mut impl Write,
    out_path: &Path,
) -> Result<(), SimError> {
    let (path, mut file) = open_raw(dir, group, column, n)?;
    let mut buf = vec![0u8; BUFFER_BYTES];
    let mut left = 8 * n;
    while left > 0 {
        let chunk = buf.len().min(left as usize);
        file.read_exact(&mut buf[..chunk])
            .map_err(|e| io_err(&path, e))?;
        out.write_all(&buf[..chunk])
            .map_err(|e| io_err(out_path, e))?;
        left -= chunk as u64;
    }
    Ok(())
}

/// Streams the rows of columns `columns` (0 = time, k = channel k) of group `group` (n rows) to
/// `row`, reading the raw files in lockstep through fixed buffers; stops at the first error of
/// `row`.
pub(crate) fn read_raw_rows(
    dir: &Path,
    group: &str,
    columns: &[usize],
    n: u64,
    mut row: impl FnMut(&[f64]) -> Result<(), SimError>,
) -> Result<(), SimError> {
    let mut readers = Vec::with_capacity(columns.len());
    for &k in columns {
        let (path, file) = open_raw(dir, group, k, n)?;
        readers.push((path, BufReader::with_capacity(BUFFER_BYTES, file)));
    }
    let mut values = vec![0.0; columns.len()];
    let mut b = [0u8; 8];
    for _ in 0..n {
        for ((path, r), v) in readers.iter_mut().zip(&mut values) {
            r.read_exact(&mut b).map_err(|e| io_err(path, e))?;
            *v = f64::from_le_bytes(b);
        }
        row(&values)?;
    }
    Ok(())
}

/// The NPY (format 1.0) header of a 1-D little-endian `f64` array of `n` values: magic,
/// version, header length, the dictionary numpy writes, padded with spaces and a newline so
/// that the data starts on a 64-byte boundary. Written here rather than through `npyz`'s
/// element-by-element writer so that the data can be copied from the raw column in bulk.
fn npy_header_f64(n: u64) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({n},), }}");
    let unpadded = 10 + dict.len() + 1;
    let pad = unpadded.div_ceil(64) * 64 - unpadded;
    let len = u16::try_from(dict.len() + pad + 1).expect("a 1-D header is short");
    let mut h = Vec::with_capacity(unpadded + pad);
    h.extend_from_slice(b"\x93NUMPY\x01\x00");
    h.extend_from_slice(&len.to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h.extend(std::iter::repeat_n(b' ', pad));
    h.push(b'\n');
    h
}

/// `result` of writing the file `path` that is assembled at finish (`.npz`, `.mat`); on an error
/// the half-written file is removed (best effort), so a full disk leaves no truncated file that
/// a reader could take for a whole one.
fn removed_on_error(path: PathBuf, result: Result<(), SimError>) -> Result<PathBuf, SimError> {
    if result.is_err() {
        let _ = std::fs::remove_file(&path);
    }
    result.map(|()| path)
}

/// The file under a zip writer. It passes writes and seeks through until the first error, which
/// it returns, then swallows everything: zip 0.6 finalises an unfinished `ZipWriter` in its
/// `Drop` and prints "ZipWriter drop failed" to stderr when that fails, so the writer dropped
/// after an error (disk full) must find a sink that accepts. After the error it keeps a
/// virtual position (`pos`, `end`), so zip's size arithmetic (end of member - its start) stays
/// consistent. `failed` stays set, so a finish that went through a swallowed write is still
/// reported as failed.
#[derive(Debug)]
struct Sink<W> {
    inner: W,
    failed: bool,
    /// Position in the file \[bytes\] and the furthest reached.
    pos: u64,
    end: u64,
}

impl<W> Sink<W> {
    fn new(inner: W) -> Self {
        Self {
            inner,
            failed: false,
            pos: 0,
            end: 0,
        }
    }

    /// The inner writer, or an error when a write failed earlier.
    fn into_inner(self) -> std::io::Result<W> {
        if self.failed {
            return Err(std::io::Error::other(
                "an earlier write to this file failed",
            ));
        }
        Ok(self.inner)
    }

    fn moved_to(&mut self, pos: u64) {
        self.pos = pos;
        self.end = self.end.max(pos);
    }
}

impl<W: Write> Write for Sink<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = if self.failed {
            buf.len()
        } else {
            self.inner.write(buf).inspect_err(|_| self.failed = true)?
        };
        self.moved_to(self.pos + n as u64);
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if self.failed {
            return Ok(());
        }
        self.inner.flush().inspect_err(|_| self.failed = true)
    }
}

impl<W: std::io::Seek> std::io::Seek for Sink<W> {
    fn seek(&mut self, to: std::io::SeekFrom) -> std::io::Result<u64> {
        use std::io::SeekFrom;
        let pos = if self.failed {
            match to {
                SeekFrom::Start(p) => p,
                SeekFrom::Current(d) => self.pos.saturating_add_signed(d),
                SeekFrom::End(d) => self.end.saturating_add_signed(d),
            }
        } else {
            self.inner.seek(to).inspect_err(|_| self.failed = true)?
        };
        self.moved_to(pos);
        Ok(pos)
    }
}

/// Writes `<group>.npz` from the raw columns: arrays `t` and one per channel, named as the
/// channels (`np.load(f)["string.strain_gauge_0"]`), each 1-D `<f8` of length n, stored (not
/// compressed) zip members `<name>.npy` whose data is copied from the raw column in bulk.
pub(crate) fn write_npz(dir: &Path, g: &Group) -> Result<PathBuf, SimError> {
    let path = dir.join(format!("{}.npz", g.name));
    let written = write_npz_to(dir, g, &path);
    removed_on_error(path, written)
}

fn write_npz_to(dir: &Path, g: &Group, path: &Path) -> Result<(), SimError> {
    let n = g.n_samples;
    let e = |err: std::io::Error| io_err(path, err);
    let file = File::create(path).map_err(e)?;
    let sink = BufWriter::with_capacity(BUFFER_BYTES, Sink::new(file));
    let mut zip = zip::ZipWriter::new(sink);
    let options = zip::write::FileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        // A fixed date keeps the file identical from run to run.
        .last_modified_time(zip::DateTime::default())
        // zip64 entries when a member could pass 4 GiB (header slack included).
        .large_file(8 * n + 4096 > u64::from(u32::MAX));
    let header = npy_header_f64(n);
    let names = std::iter::once("t").chain(g.channels.iter().map(|c| c.name.as_str()));
    for (k, name) in names.enumerate() {
        zip.start_file(format!("{name}.npy"), options)
            .map_err(|z| e(z.into()))?;
        zip.write_all(&header).map_err(e)?;
        copy_raw(dir, &g.name, k, n, &mut zip, path)?;
    }
    let w = zip.finish().map_err(|z| e(z.into()))?;
    let sink = w.into_inner().map_err(|err| e(err.into_error()))?;
    sink.into_inner().map_err(e)?.sync_all().map_err(e)
}

/// Largest data element of one `.mat` variable \[bytes\]: MATLAB reads level-5 (`-v6`/`-v7`)
/// variables below 2 GiB only (the format's element size is a u32, MATLAB's limit is 2^31 bytes).
const MAT_MAX_ELEMENT_BYTES: u64 = i32::MAX as u64;

/// Bytes of the miMATRIX element of a double column of `n` values named `name` (its tag
/// excluded): array flags (16), dimensions (16), name (8 + padded to 8), real part (8 + 8n).
fn mat_element_bytes(name: &str, n: u64) -> u64 {
    16 + 16 + 8 + (name.len() as u64).div_ceil(8) * 8 + 8 + 8 * n
}

/// True when a group of `n` samples fits in a `.mat` file: every variable (channel names are at
/// most 63 characters) below MATLAB's 2 GiB level-5 limit.
pub(crate) fn mat_fits(n: u64) -> bool {
    mat_element_bytes(&"x".repeat(63), n) <= MAT_MAX_ELEMENT_BYTES
}

/// Writes `<group>.mat` (MATLAB level 5, uncompressed) from the raw columns: `t` and one n×1
/// double column per channel, named by its MATLAB name, in column order. The sizes are known at
/// finish, so each element is written straight from its raw file (the group is never in memory).
/// The caller checks [`mat_fits`].
pub(crate) fn write_mat(dir: &Path, g: &Group) -> Result<PathBuf, SimError> {
    let path = dir.join(format!("{}.mat", g.name));
    let written = write_mat_to(dir, g, &path);
    removed_on_error(path, written)
}

fn write_mat_to(dir: &Path, g: &Group, path: &Path) -> Result<(), SimError> {
    let n = g.n_samples;
    let e = |err: std::io::Error| io_err(path, err);
    let file = File::create(path).map_err(e)?;
    let mut w = BufWriter::with_capacity(BUFFER_BYTES, file);
    // Header: 116 bytes of text (fixed, so the same run gives the same bytes), 8 bytes of
    // subsystem offset (none), version 0x0100 and the endian indicator `IM` (little endian).
    let text = b"MATLAB 5.0 MAT-file, Platform: GLNXA64, written by tophammer";
    let mut header = [b' '; 128];
    header[..text.len()].copy_from_slice(text);
    header[116..124].fill(0);
    header[124..126].copy_from_slice(&0x0100u16.to_le_bytes());
    header[126..128].copy_from_slice(b"IM");
    w.write_all(&header).map_err(e)?;
    let names = std::iter::once("t").chain(g.channels.iter().map(|c| c.mat_name.as_str()));
    for (k, name) in names.enumerate() {
        let bytes = mat_element_bytes(name, n);
        if bytes > MAT_MAX_ELEMENT_BYTES {
            return Err(e(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "variable `{name}` of {n} samples exceeds the 2 GiB of a level-5 .mat variable"
                ),
            )));
        }
        let dims_rows = i32::try_from(n).map_err(|_| {
            e(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!("{n} rows do not fit a .mat dimension"),
            ))
        })?;
        let padded_name = (name.len()).div_ceil(8) * 8;
        let mut head = Vec::with_capacity(64 + padded_name);
        let mut u32le = |v: u32| head.extend_from_slice(&v.to_le_bytes());
        // miMATRIX tag; the element's size is known before its data.
        u32le(MI_MATRIX);
        u32le(bytes as u32);
        // Array flags: class double, no complex/global/logical flag.
        u32le(MI_UINT32);
        u32le(8);
        u32le(MX_DOUBLE_CLASS);
        u32le(0);
        // Dimensions n × 1.
        u32le(MI_INT32);
        u32le(8);
        u32le(dims_rows as u32);
        u32le(1);
        // Name, padded with zeros to 8 bytes.
        u32le(MI_INT8);
        u32le(name.len() as u32);
        head.extend_from_slice(name.as_bytes());
        head.resize(head.len() + padded_name - name.len(), 0);
        // Real part: n little-endian doubles.
        head.extend_from_slice(&MI_DOUBLE.to_le_bytes());
        head.extend_from_slice(&((8 * n) as u32).to_le_bytes());
        w.write_all(&head).map_err(e)?;
        copy_raw(dir, &g.name, k, n, &mut w, path)?;
    }
    let file = w.into_inner().map_err(|err| e(err.into_error()))?;
    file.sync_all().map_err(e)
}

/// Level-5 data types and array class used by [`write_mat`].
const MI_INT8: u32 = 1;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_DOUBLE: u32 = 9;
const MI_MATRIX: u32 = 14;
const MX_DOUBLE_CLASS: u32 = 6;

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Cursor, Seek, SeekFrom};

    /// A file that fills up: accepts `room` bytes, then fails every write with "no space".
    #[derive(Debug)]
    struct FullAfter {
        file: Cursor<Vec<u8>>,
        room: u64,
    }

    impl Write for FullAfter {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            if self.file.position() + buf.len() as u64 > self.room {
                return Err(std::io::Error::from(std::io::ErrorKind::StorageFull));
            }
            self.file.write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Seek for FullAfter {
        fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
            self.file.seek(pos)
        }
    }

    #[test]
    fn a_zip_writer_failing_on_a_full_disk_reports_once_and_finalises_silently() {
        // zip 0.6 prints "ZipWriter drop failed" when the finalisation in its Drop fails; through
        // the sink it cannot fail after the first error: a second finish (what Drop does)
        // succeeds, while the sink still says the file is broken.
        let full = FullAfter {
            file: Cursor::new(Vec::new()),
            room: 10_000,
        };
        let mut zip = zip::ZipWriter::new(BufWriter::with_capacity(4096, Sink::new(full)));
        let stored =
            zip::write::FileOptions::default().compression_method(zip::CompressionMethod::Stored);
        zip.start_file("t.npy", stored).unwrap();
        let first = zip.write_all(&[7u8; 100_000]).unwrap_err();
        assert_eq!(first.kind(), std::io::ErrorKind::StorageFull, "{first}");
        let w = zip
            .finish()
            .expect("finalising after the error must not fail (Drop would print)");
        let sink = w.into_inner().expect("the buffer flushes into the sink");
        assert!(sink.failed, "the sink remembers the failed write");
        assert!(
            sink.into_inner().is_err(),
            "a file that lost a write is not handed back as good"
        );
    }

    #[test]
    fn mat_size_limit_is_matlab_s_2_gib_per_variable() {
        // 63-character names: 16 + 16 + 8 + 64 + 8 = 112 bytes besides the data.
        let max_n = (MAT_MAX_ELEMENT_BYTES - 112) / 8;
        assert!(mat_fits(0));
        assert!(mat_fits(max_n));
        assert!(!mat_fits(max_n + 1));
        assert_eq!(mat_element_bytes("t", 0), 56);
        assert_eq!(mat_element_bytes("abcdefgh", 2), 72);
        assert_eq!(mat_element_bytes("abcdefghi", 2), 80);
    }
}
