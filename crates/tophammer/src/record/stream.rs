//! Streaming writers of one group and the assembly of its binary files at finish.
//!
//! While running, a group `g` writes `g.csv` (if enabled) and one raw little-endian `f64` file
//! per column under `.raw/g/` (`0.f64` is time, `k.f64` is channel k). At finish the raw columns
//! are copied into `g.npz` (stored, not compressed, zip64 when large) and `g.mat` (MATLAB level 5,
//! through `matrw`, which holds the whole group in memory), then `.raw/` is removed.

use super::{Group, OutputFormats};
use crate::error::SimError;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

/// Buffer of each writer [bytes]: large enough that a row costs a memcpy, small enough that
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
        let mut raw = Vec::new();
        if formats.npz || formats.mat {
            let raw_dir = dir.join(RAW_DIR).join(&g.name);
            std::fs::create_dir_all(&raw_dir).map_err(|e| io_err(&raw_dir, e))?;
            for k in 0..=g.channels.len() {
                raw.push(create(raw_path(dir, &g.name, k))?);
            }
        }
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
        if !self.raw.is_empty() {
            let (path, w) = &mut self.raw[0];
            w.write_all(&t.to_le_bytes()).map_err(|e| io_err(path, e))?;
            for ((path, w), v) in self.raw[1..].iter_mut().zip(values) {
                w.write_all(&v.to_le_bytes()).map_err(|e| io_err(path, e))?;
            }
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

/// Streams raw column `column` of group `group` (n values) to `sink`, in chunks.
fn read_raw(
    dir: &Path,
    group: &str,
    column: usize,
    n: u64,
    mut sink: impl FnMut(f64) -> std::io::Result<()>,
) -> Result<(), SimError> {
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
    let mut r = BufReader::with_capacity(BUFFER_BYTES, file);
    let mut b = [0u8; 8];
    for _ in 0..n {
        r.read_exact(&mut b).map_err(|e| io_err(&path, e))?;
        sink(f64::from_le_bytes(b)).map_err(|e| io_err(&path, e))?;
    }
    Ok(())
}

/// Writes `<group>.npz` from the raw columns: arrays `t` and one per channel, named as the
/// channels (`np.load(f)["string.strain_gauge_0"]`), each 1-D `<f8` of length n.
pub(crate) fn write_npz(dir: &Path, g: &Group) -> Result<PathBuf, SimError> {
    use npyz::WriterBuilder;
    let path = dir.join(format!("{}.npz", g.name));
    let n = g.n_samples;
    let e = |err: std::io::Error| io_err(&path, err);
    let mut npz = npyz::npz::NpzWriter::create(&path).map_err(e)?;
    let options = zip::write::FileOptions::default()
        .compression_method(zip::CompressionMethod::Stored)
        // A fixed date keeps the file identical from run to run.
        .last_modified_time(zip::DateTime::default())
        // zip64 entries when a member could pass 4 GiB (header slack included).
        .large_file(8 * n + 4096 > u64::from(u32::MAX));
    let names = std::iter::once("t").chain(g.channels.iter().map(|c| c.name.as_str()));
    for (k, name) in names.enumerate() {
        let mut w = npz
            .array::<f64>(name, options)
            .map_err(e)?
            .default_dtype()
            .shape(&[n])
            .begin_nd()
            .map_err(e)?;
        read_raw(dir, &g.name, k, n, |v| w.push(&v))?;
        w.finish().map_err(e)?;
    }
    let w = npz.zip_writer().finish().map_err(|z| e(z.into()))?;
    let file = w.into_inner().map_err(|err| e(err.into_error()))?;
    file.sync_all().map_err(e)?;
    Ok(path)
}

/// Writes `<group>.mat` (MATLAB level 5, uncompressed) from the raw columns: `t` and one n×1
/// double column per channel, named by its MATLAB name. `matrw` needs the whole group in memory.
pub(crate) fn write_mat(dir: &Path, g: &Group) -> Result<PathBuf, SimError> {
    use matrw::{MatFile, MatVariable, MatlabType, NumericArray};
    let path = dir.join(format!("{}.mat", g.name));
    let n = g.n_samples;
    let invalid = |msg: String| {
        io_err(
            &path,
            std::io::Error::new(std::io::ErrorKind::InvalidData, msg),
        )
    };
    let Some(path_str) = path.to_str() else {
        return Err(invalid(
            "the results path is not valid UTF-8, which the .mat writer needs".to_string(),
        ));
    };
    let mut mat = MatFile::new();
    let names = std::iter::once("t").chain(g.channels.iter().map(|c| c.mat_name.as_str()));
    for (k, name) in names.enumerate() {
        let mut column = Vec::with_capacity(n as usize);
        read_raw(dir, &g.name, k, n, |v| {
            column.push(v);
            Ok(())
        })?;
        let array = NumericArray::new(vec![n as usize, 1], MatlabType::F64(column), None)
            .map_err(|err| invalid(format!("matrw refused column `{name}`: {err:?}")))?;
        // Names were checked in add_channel against matrw's rule (it panics on invalid ones).
        mat.insert(name, MatVariable::NumericArray(array));
    }
    matrw::save_matfile_v7(path_str, mat, false)
        .map_err(|err| invalid(format!("matrw could not write the file: {err:?}")))?;
    // matrw writes the creation date into the 116-byte header text: replace it by a fixed text
    // so that the same run gives the same file, byte for byte.
    fix_mat_header(&path).map_err(|err| io_err(&path, err))?;
    // matrw 0.1 ignores write errors, and it may store a lossless column in a smaller type, so
    // the file size says little: read the file back and check every variable and its shape.
    let back = matrw::load_matfile(path_str)
        .map_err(|err| invalid(format!("the written .mat file does not read back: {err:?}")))?;
    let names = std::iter::once("t").chain(g.channels.iter().map(|c| c.mat_name.as_str()));
    for name in names {
        if !back.contains(name) || back[name].dim() != vec![n as usize, 1] {
            return Err(invalid(format!(
                "the written .mat file lacks `{name}` as a {n}x1 column (disk full?)"
            )));
        }
    }
    Ok(path)
}

/// Overwrites the descriptive text of a level-5 MAT header (its first 116 bytes) with a fixed
/// text padded with spaces.
fn fix_mat_header(path: &Path) -> std::io::Result<()> {
    use std::io::{Seek, SeekFrom, Write};
    let text = b"MATLAB 5.0 MAT-file, Platform: GLNXA64, written by tophammer";
    let mut header = [b' '; 116];
    header[..text.len()].copy_from_slice(text);
    let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
    f.seek(SeekFrom::Start(0))?;
    f.write_all(&header)?;
    f.sync_all()
}
