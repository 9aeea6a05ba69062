//! Reading sample tables and writing results.
//!
//! Input formats, chosen by the file name and then by the first data line:
//! - CSV (`,`; `.csv`), TSV (tab; `.tsv`, `.tab`), or text whose fields are
//!   separated by any run of spaces and tabs (anything else without a comma or
//!   a tab in its first line). A `.gz` suffix is decompressed on the fly.
//!   Blank lines and lines starting with `#` are skipped.
//! - Header: the first line is a header when any of its fields is not a
//!   number; without one, columns are named `column_1`, `column_2`, ...
//! - Columns are chosen by header name (exact, then ignoring case) or by
//!   1-based index (`--column 3` is the third field); a number is always read
//!   as an index.
//! - Time column: the header field `t`, `timestamp`, or any name starting with
//!   `time` (ignoring case, e.g. `Time (s)`), or the one named by
//!   `--time-column`, in seconds. It must not go
//!   backwards (a repeated time is counted and reported); the sampling rate is then 1 / median(dt) unless `--fs` is given,
//!   and 100 Hz when there is neither.
//! - Only the chosen columns and the time column are parsed, so other columns
//!   may hold text; every row must have as many fields as the first.
//! - A headerless file with a single line of several numbers (one axis written
//!   as one row) is read as one column, one sample per field.
//!
//! - Only the chosen columns and the time column are kept, as f64 (8 bytes
//!   per sample and column), never the whole text. Cost O(N) time; memory 8 N
//!   bytes per column kept (up to twice that while a column's vector grows
//!   during the read). A regular CSV or TSV file is parsed in blocks of 4 MiB
//!   cut at lines' ends, side by side on the thread pool (at most two batches
//!   of 2 blocks per thread in memory); other inputs one record at a time
//!   (see `read_table_in_blocks`). Both give the same values and messages.
//! - [`RowReader`] gives the rows one at a time, each as soon as its line has
//!   arrived (`iemd stream`), by the same rules and with the same messages,
//!   except that a headerless line of several numbers is always one row.
//!
//! Outputs go to a temporary file in the target's directory that is renamed
//! over the target when complete, so a failure never leaves half a file;
//! `-` is standard output. Floats are written with Rust's `{}` formatting of
//! `f64`, the shortest text that reads back to the same value.

use std::fs::File;
use std::io::{self, BufRead, BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use csv::StringRecord;
use flate2::read::MultiGzDecoder;

use crate::error::{CliError, Result};

/// Sampling rate used when neither `--fs` nor a time column gives one.
pub const DEFAULT_FS: f64 = 100.0;

/// Where data comes from or goes to: a file, or `-` for standard input/output.
#[derive(Debug, Clone, PartialEq)]
pub enum Place {
    Std,
    File(PathBuf),
}

impl Place {
    pub fn parse(s: &str) -> Place {
        if s == "-" {
            Place::Std
        } else {
            Place::File(PathBuf::from(s))
        }
    }

    /// The name used in messages.
    pub fn name(&self) -> String {
        match self {
            Place::Std => "<stdin>".to_string(),
            Place::File(p) => p.display().to_string(),
        }
    }
}

/// A column chosen on the command line: a 1-based index or a header name.
#[derive(Debug, Clone, PartialEq)]
pub enum ColumnSpec {
    Index(usize),
    Name(String),
}

impl ColumnSpec {
    pub fn parse(s: &str) -> ColumnSpec {
        match s.trim().parse::<usize>() {
            Ok(i) => ColumnSpec::Index(i),
            Err(_) => ColumnSpec::Name(s.trim().to_string()),
        }
    }
}

/// One column read from a table.
#[derive(Debug, Clone)]
pub struct Column {
    pub name: String,
    pub values: Vec<f64>,
}

/// How the sampling rate was found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FsSource {
    Option,
    TimeColumn,
    Default,
}

impl FsSource {
    pub fn as_str(self) -> &'static str {
        match self {
            FsSource::Option => "option",
            FsSource::TimeColumn => "time_column",
            FsSource::Default => "default",
        }
    }
}

/// The columns asked for, the time column if there is one, and the rate.
#[derive(Debug, Clone)]
pub struct Table {
    pub source: String,
    pub columns: Vec<Column>,
    pub time: Option<Column>,
    pub fs: f64,
    pub fs_source: FsSource,
    /// Largest |dt - median dt| / median dt of the time column (0 without one).
    pub time_jitter: f64,
    /// Rows whose time equals the previous row's.
    pub time_repeats: usize,
}

/// What to read.
#[derive(Debug, Clone, Default)]
pub struct Request {
    /// Columns to read; empty: the first column that is not the time column.
    pub columns: Vec<ColumnSpec>,
    /// Sampling rate in Hz; overrides the time column.
    pub fs: Option<f64>,
    /// The time column, when its name is not one that is recognised.
    pub time: Option<ColumnSpec>,
    /// Read an empty field, `nan` or `inf` in a requested column as a missing
    /// (non-finite) sample instead of refusing it; for `denoise --fill-gaps`.
    /// The time column must still be complete.
    pub allow_missing: bool,
}

/// True for header names that mark a time column, in seconds.
pub fn is_time_name(name: &str) -> bool {
    let n = name.trim().to_ascii_lowercase();
    n == "t" || n == "timestamp" || n.starts_with("time")
}

#[derive(Clone, Copy, PartialEq)]
enum Delim {
    Byte(u8),
    Whitespace,
}

/// Opens the input (decompressing `.gz`) as a buffered byte stream.
fn open(place: &Place) -> Result<Box<dyn BufRead>> {
    let name = place.name();
    Ok(match place {
        Place::Std => Box::new(BufReader::new(io::stdin())),
        Place::File(p) => {
            let f =
                File::open(p).map_err(|e| CliError::input(format!("{name}: cannot open: {e}")))?;
            if f.metadata().is_ok_and(|m| m.is_dir()) {
                return Err(CliError::input(format!(
                    "{name}: is a directory, not a table"
                )));
            }
            if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("gz")) {
                Box::new(BufReader::new(MultiGzDecoder::new(f)))
            } else {
                Box::new(BufReader::new(f))
            }
        }
    })
}

/// The lines up to and including the first one that holds data (not blank,
/// not a `#` comment), without a leading byte-order mark; and that line.
fn read_prefix(input: &mut dyn BufRead, name: &str) -> Result<(Vec<u8>, String)> {
    let mut prefix = Vec::new();
    loop {
        let start = prefix.len();
        let got = input
            .read_until(b'\n', &mut prefix)
            .map_err(|e| CliError::input(format!("{name}: cannot read: {e}")))?;
        // Spreadsheet exports often start with a byte-order mark; it is not part of the first name.
        if start == 0 && prefix.starts_with(b"\xEF\xBB\xBF") {
            prefix.drain(..3);
        }
        if got == 0 {
            return Ok((prefix, String::new()));
        }
        let line = String::from_utf8_lossy(&prefix[start..]);
        let t = line.trim();
        if !t.is_empty() && !t.starts_with('#') {
            let t = t.to_string();
            return Ok((prefix, t));
        }
    }
}

/// The delimiter: from the file name, else from the first data line.
fn delimiter(place: &Place, first: &str) -> Delim {
    if let Place::File(p) = place {
        let lower = p.to_string_lossy().to_ascii_lowercase();
        let stem = lower.strip_suffix(".gz").unwrap_or(&lower);
        if stem.ends_with(".csv") {
            return Delim::Byte(b',');
        }
        if stem.ends_with(".tsv") || stem.ends_with(".tab") {
            return Delim::Byte(b'\t');
        }
    }
    if first.contains(',') {
        Delim::Byte(b',')
    } else if first.contains('\t') {
        Delim::Byte(b'\t')
    } else {
        Delim::Whitespace
    }
}

/// Records of a table, each with its 1-based line number, read as a stream:
/// only the current record is held, never the whole text.
enum Records {
    /// A CSV reader and the number of lines of the input before its first.
    Csv(csv::Reader<Box<dyn Read>>, u64),
    Whitespace {
        input: Box<dyn BufRead>,
        line: u64,
        buf: String,
    },
}

impl Records {
    fn new(input: Box<dyn Read>, delim: Delim) -> Self {
        Records::starting_at(input, delim, 1)
    }

    /// Records of `input`, whose first line is line `first_line` of the table.
    fn starting_at(input: Box<dyn Read>, delim: Delim, first_line: u64) -> Self {
        match delim {
            Delim::Byte(b) => Records::Csv(
                csv::ReaderBuilder::new()
                    .has_headers(false)
                    .delimiter(b)
                    .flexible(true)
                    .comment(Some(b'#'))
                    // Fields are trimmed where they are read (names, samples,
                    // the time column), not here: the reader's own trimming
                    // builds a new record for every row, which under `perf`
                    // was half the time of `iemd allan` on 1e7 rows.
                    .from_reader(input),
                first_line - 1,
            ),
            Delim::Whitespace => Records::Whitespace {
                input: Box::new(BufReader::new(input)),
                line: first_line - 1,
                buf: String::new(),
            },
        }
    }

    /// Reads the next record into `rec`; returns its line, or None at the end.
    fn next(&mut self, rec: &mut StringRecord, name: &str) -> Result<Option<u64>> {
        match self {
            Records::Csv(r, before) => match r.read_record(rec) {
                Ok(true) => Ok(Some(rec.position().map_or(0, |p| p.line()) + *before)),
                Ok(false) => Ok(None),
                Err(e) => {
                    let line = e
                        .position()
                        .map_or(String::new(), |p| format!(" line {}:", p.line() + *before));
                    let what = match e.kind() {
                        csv::ErrorKind::Utf8 { .. } => "not UTF-8 text".to_string(),
                        _ => e.to_string(),
                    };
                    Err(CliError::input(format!("{name}:{line} {what}")))
                }
            },
            Records::Whitespace { input, line, buf } => loop {
                buf.clear();
                *line += 1;
                match input.read_line(buf) {
                    Ok(0) => return Ok(None),
                    Ok(_) => {}
                    Err(e) if e.kind() == io::ErrorKind::InvalidData => {
                        return Err(CliError::input(format!(
                            "{name}: line {line}: not UTF-8 text"
                        )));
                    }
                    Err(e) => {
                        return Err(CliError::input(format!("{name}: cannot read: {e}")));
                    }
                }
                let t = buf.trim();
                if t.is_empty() || t.starts_with('#') {
                    continue;
                }
                rec.clear();
                t.split_whitespace().for_each(|f| rec.push_field(f));
                return Ok(Some(*line));
            },
        }
    }
}

fn is_number(s: &str) -> bool {
    s.trim().parse::<f64>().is_ok()
}

/// Parses one sample that may be missing: an empty field is NaN, and `nan` or
/// `inf` are kept as they are, for the denoiser's gap filling to handle.
fn parse_sample(s: &str, source: &str, line: u64, col: usize, col_name: &str) -> Result<f64> {
    let t = s.trim();
    if t.is_empty() {
        return Ok(f64::NAN);
    }
    match t.parse::<f64>() {
        Ok(v) => Ok(v),
        Err(_) => parse_field(s, source, line, col, col_name),
    }
}

/// Parses one field; the error names file, line, column and value.
fn parse_field(s: &str, source: &str, line: u64, col: usize, col_name: &str) -> Result<f64> {
    let at = || format!("{source}: line {line}, column {} ({col_name:?})", col + 1);
    let s = s.trim();
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(CliError::input(format!(
            "{}: {s:?} is not a finite number",
            at()
        ))),
        Err(_) => Err(CliError::input(format!("{}: {s:?} is not a number", at()))),
    }
}

/// Finds the 0-based index of a requested column.
fn resolve(spec: &ColumnSpec, names: &[String], source: &str) -> Result<usize> {
    let listing = || {
        let shown: Vec<String> = names.iter().take(12).map(|n| format!("{n:?}")).collect();
        let more = if names.len() > 12 { ", ..." } else { "" };
        format!("{}{more}", shown.join(", "))
    };
    match spec {
        ColumnSpec::Index(i) => {
            if *i >= 1 && *i <= names.len() {
                Ok(i - 1)
            } else {
                Err(CliError::input(format!(
                    "{source}: no column {i}: columns are numbered 1 to {} ({})",
                    names.len(),
                    listing()
                )))
            }
        }
        ColumnSpec::Name(n) => names
            .iter()
            .position(|h| h == n)
            .or_else(|| names.iter().position(|h| h.eq_ignore_ascii_case(n)))
            .ok_or_else(|| {
                CliError::input(format!(
                    "{source}: no column {n:?}; columns are {}",
                    listing()
                ))
            }),
    }
}

/// Reads the requested columns of a table (see the module doc for the rules).
pub fn read_table(place: &Place, req: &Request) -> Result<Table> {
    read_table_in_blocks(place, req, FIRST_BLOCK, BLOCK)
}

/// Bytes read before the blocks are parsed in parallel (at least: reads end
/// at a line's end), and the size of each block.
const FIRST_BLOCK: usize = 1 << 20;
const BLOCK: usize = 4 << 20;

/// [`read_table`] with the sizes of the first block and of the blocks after
/// it. A regular, uncompressed CSV or TSV file whose first block holds a data
/// row after the header is parsed block by block, the blocks of a batch (2
/// per thread) side by side on the thread pool while the next batch is read,
/// with the same values and messages as the one-record-at-a-time reader. A
/// block is cut at a line's end, and a newline ends a record only outside
/// quotes, so a file with a `"` anywhere is read again from the start one
/// record at a time, as are standard input, `.gz` files, pipes and text
/// separated by spaces. Cost: the same work as one record at a time, spread
/// over the threads; the one-record reader's work is the CSV reader's and
/// the float parsing, both per row. Measured on 2 cores, five runs each,
/// `iemd allan -q -c gyro_x` of a simulated 1e7-row file
/// (`time,truth_x,gyro_x`, 168 MB): 0.69-0.81 s against 0.96-1.05 s one
/// record at a time (the whole process, Allan deviation included); of
/// 3 columns of 1e7 rows (328 MB): 1.57-1.72 s against 2.23-2.30 s, peak
/// memory 634 MB against 774 MB. A hand-written splitter of lines without
/// quotes, tried in the CSV reader's place, was 7% faster (0.77 s against
/// 0.82 s), too little for a parser of our own.
fn read_table_in_blocks(place: &Place, req: &Request, first: usize, block: usize) -> Result<Table> {
    let Place::File(path) = place else {
        return read_from(place, open(place)?, req);
    };
    let size = std::fs::metadata(path)
        .ok()
        .filter(|m| m.is_file())
        .map(|m| m.len());
    let gz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gz"));
    let (Some(size), false) = (size, gz) else {
        return read_from(place, open(place)?, req);
    };
    let source = place.name();
    let file =
        File::open(path).map_err(|e| CliError::input(format!("{source}: cannot open: {e}")))?;
    // Its own reader (not `open`'s boxed one): it is read on the pool.
    let mut input = BufReader::new(file);
    let head = read_block(&mut input, first, &source)?;
    let more = !input
        .fill_buf()
        .map_err(|e| CliError::input(format!("{source}: cannot read: {e}")))?
        .is_empty();
    let whole = |head: Vec<u8>, input: BufReader<File>| {
        read_from(place, Box::new(io::Cursor::new(head).chain(input)), req)
    };
    if !more || head.contains(&b'"') {
        return whole(head, input);
    }
    let (_, first_data) = read_prefix(&mut io::Cursor::new(&head[..]), &source)?;
    let Delim::Byte(delim) = delimiter(place, &first_data) else {
        return whole(head, input);
    };
    // Where the head holds no data row after the header (or ends in a bad
    // one), the one-record reader gives the answer, or the error, for the
    // whole file.
    let Ok(Head {
        mut records,
        mut rec,
        names,
        has_header,
        first,
    }) = read_head(place, Box::new(io::Cursor::new(head.clone())), req)
    else {
        return whole(head, input);
    };
    let mut pending = vec![first];
    if !has_header && names.len() > 1 {
        // Whether the table is a single row is known only after a second one.
        match records.next(&mut rec, &source)? {
            Some(line) => pending.push((line, rec.clone())),
            None => return whole(head, input),
        }
    }
    let mut parser = RowParser::new(names, pending[0].0, req, &source)?;
    let mut rows = Rows::new(parser.picked.len());
    rows.take_all(&mut parser, &mut records, &mut rec, &pending, &source)?;
    // The rows to come, from the head's bytes per row: one allocation of the
    // columns instead of a doubling (and a copy) every so often.
    let expected = (size as f64 / head.len() as f64 * rows.cols[0].len() as f64 * 1.05) as usize;
    rows.cols
        .iter_mut()
        .for_each(|c| c.reserve(expected.saturating_sub(c.len())));
    if parser.time.is_some() {
        rows.time.reserve(expected.saturating_sub(rows.time.len()));
    }

    let per_batch = 2 * rayon::current_num_threads();
    let mut lines_before = newlines(&head);
    drop(head);
    // A batch: blocks and the line each starts at; None where a block holds a quote.
    type Batch = Option<Vec<(Vec<u8>, u64)>>;
    let mut read_batch = |input: &mut BufReader<File>| -> Result<Batch> {
        let mut batch = Vec::with_capacity(per_batch);
        while batch.len() < per_batch {
            let b = read_block(input, block, &source)?;
            if b.is_empty() {
                break;
            }
            if b.contains(&b'"') {
                return Ok(None);
            }
            batch.push((b, lines_before + 1));
            lines_before += newlines(&batch.last().unwrap().0);
        }
        Ok(Some(batch))
    };
    let parse_batch = |batch: Vec<(Vec<u8>, u64)>, parser: &RowParser| {
        use rayon::prelude::*;
        batch
            .into_par_iter()
            .map(|(b, first_line)| {
                let mut p = parser.clone();
                p.prev_time = None;
                p.repeats = 0;
                let mut rows = Rows::new(p.picked.len());
                let input = Box::new(io::Cursor::new(b));
                let mut records = Records::starting_at(input, Delim::Byte(delim), first_line);
                let got =
                    rows.take_all(&mut p, &mut records, &mut StringRecord::new(), &[], &source);
                (rows, p.repeats, got)
            })
            .collect::<Vec<_>>()
    };
    let mut next = read_batch(&mut input)?;
    loop {
        let Some(batch) = next else {
            // A quoted field may hold a newline: read the whole file again.
            return read_from(place, open(place)?, req);
        };
        if batch.is_empty() {
            break;
        }
        let (parsed, following) =
            rayon::join(|| parse_batch(batch, &parser), || read_batch(&mut input));
        for (block_rows, repeats, got) in parsed {
            rows.append(block_rows, &mut parser, repeats, &source)?;
            got?;
        }
        next = following?;
    }
    finish_table(&source, parser, rows, req)
}

/// The number of lines that end in `bytes`.
fn newlines(bytes: &[u8]) -> u64 {
    bytes.iter().filter(|&&b| b == b'\n').count() as u64
}

/// At least `at_least` bytes of `input` (fewer only at its end), up to the end
/// of a line.
fn read_block(input: &mut dyn BufRead, at_least: usize, source: &str) -> Result<Vec<u8>> {
    let cannot = |e: io::Error| CliError::input(format!("{source}: cannot read: {e}"));
    let mut b = Vec::with_capacity(at_least + 256);
    input
        .take(at_least as u64)
        .read_to_end(&mut b)
        .map_err(cannot)?;
    if !b.ends_with(b"\n") {
        input.read_until(b'\n', &mut b).map_err(cannot)?;
    }
    Ok(b)
}

/// Parses a table already read as text: what [`read_table`] does after
/// opening. `place` names the input in messages and, by its extension, sets
/// the delimiter.
pub fn parse_table(place: &Place, text: &str, req: &Request) -> Result<Table> {
    read_from(
        place,
        Box::new(io::Cursor::new(text.as_bytes().to_vec())),
        req,
    )
}

/// The bytes of an input as text, without a leading byte-order mark; an
/// error names the first line that is not UTF-8.
pub fn decode_text(name: &str, mut bytes: Vec<u8>) -> Result<String> {
    // Spreadsheet exports often start with a byte-order mark; it is not part of the first name.
    if bytes.starts_with(b"\xEF\xBB\xBF") {
        bytes.drain(..3);
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        CliError::input(format!("{name}: line {line}: not UTF-8 text"))
    })
}

/// The start of a table: its records, the column names, and its first data
/// record (the line after the header, or the first line) with its line.
struct Head {
    records: Records,
    rec: StringRecord,
    names: Vec<String>,
    has_header: bool,
    first: (u64, StringRecord),
}

/// Reads up to and including the first data record of `input`, an opened
/// `place`: nothing after it, so a stream's later rows may not exist yet.
fn read_head(place: &Place, mut input: Box<dyn BufRead>, req: &Request) -> Result<Head> {
    let source = place.name();
    let (prefix, first_data) = read_prefix(&mut input, &source)?;
    let delim = delimiter(place, &first_data);
    let mut records = Records::new(Box::new(io::Cursor::new(prefix).chain(input)), delim);
    let mut rec = StringRecord::new();

    let Some(first_line) = records.next(&mut rec, &source)? else {
        return Err(CliError::input(format!(
            "{source}: no data: the file is empty"
        )));
    };
    let has_header = rec
        .iter()
        .any(|f| !(is_number(f) || req.allow_missing && f.trim().is_empty()));
    let width = rec.len();
    let names: Vec<String> = if has_header {
        rec.iter().map(|f| f.trim().to_string()).collect()
    } else {
        (1..=width).map(|i| format!("column_{i}")).collect()
    };
    let first = if has_header {
        match records.next(&mut rec, &source)? {
            Some(line) => (line, rec.clone()),
            None => {
                return Err(CliError::input(format!(
                    "{source}: no data: line {first_line} is a header and no data rows follow"
                )));
            }
        }
    } else {
        (first_line, rec.clone())
    };
    Ok(Head {
        records,
        rec,
        names,
        has_header,
        first,
    })
}

/// The table read from `input`, an opened `place`.
fn read_from(place: &Place, input: Box<dyn BufRead>, req: &Request) -> Result<Table> {
    let source = place.name();
    let Head {
        mut records,
        mut rec,
        names,
        has_header,
        first,
    } = read_head(place, input, req)?;
    if !has_header && names.len() > 1 {
        // A single headerless row of numbers is one series written as a row.
        let second = records.next(&mut rec, &source)?;
        let Some(second) = second else {
            return single_row(&source, &first.1, first.0, req);
        };
        let pending = [first, (second, rec.clone())];
        return read_rows(&source, names, &mut records, &mut rec, &pending, req);
    }
    read_rows(&source, names, &mut records, &mut rec, &[first], req)
}

/// The one-row case: every field is a sample of one series.
fn single_row(source: &str, row: &StringRecord, line: u64, req: &Request) -> Result<Table> {
    let name = "column_1";
    let fits = req.time.is_none()
        && match req.columns.as_slice() {
            [] | [ColumnSpec::Index(1)] => true,
            [ColumnSpec::Name(n)] => n == name,
            _ => false,
        };
    if !fits {
        return Err(CliError::input(format!(
            "{source}: one line of {} numbers without a header is read as one column, {name:?} (or 1), without time",
            row.len()
        )));
    }
    let values = row
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if req.allow_missing {
                parse_sample(f, source, line, i, name)
            } else {
                parse_field(f, source, line, i, name)
            }
        })
        .collect::<Result<Vec<f64>>>()?;
    let (fs, fs_source) = rate(req.fs, None, source)?;
    Ok(Table {
        source: source.to_string(),
        columns: vec![Column {
            name: name.to_string(),
            values,
        }],
        time: None,
        fs,
        fs_source,
        time_jitter: 0.0,
        time_repeats: 0,
    })
}

/// Which fields of a record are read, and how: the requested columns, the
/// time column (checked to never go backwards) and the width every record
/// must have.
#[derive(Clone)]
struct RowParser {
    names: Vec<String>,
    width_line: u64,
    picked: Vec<usize>,
    time: Option<usize>,
    allow_missing: bool,
    prev_time: Option<f64>,
    /// Rows whose time equals the previous row's.
    repeats: usize,
}

impl RowParser {
    /// The columns of `req` among `names`; `width_line` is the line of the
    /// first data record, named when another record has another width.
    fn new(names: Vec<String>, width_line: u64, req: &Request, source: &str) -> Result<Self> {
        let width = names.len();
        let time = match &req.time {
            Some(spec) => Some(resolve(spec, &names, source)?),
            None => names
                .iter()
                .position(|n| is_time_name(n))
                .filter(|_| width > 1),
        };
        let picked: Vec<usize> = if req.columns.is_empty() {
            let i = (0..width).find(|&i| Some(i) != time).unwrap_or(0);
            vec![i]
        } else {
            req.columns
                .iter()
                .map(|c| resolve(c, &names, source))
                .collect::<Result<_>>()?
        };
        // The time column is read unless it is itself one of the requested columns.
        let time = time.filter(|t| !picked.contains(t));
        Ok(RowParser {
            names,
            width_line,
            picked,
            time,
            allow_missing: req.allow_missing,
            prev_time: None,
            repeats: 0,
        })
    }

    /// Parses record `r` of line `line`: the requested columns into `out`
    /// (one value each, in the order requested); returns its time.
    fn parse(
        &mut self,
        line: u64,
        r: &StringRecord,
        out: &mut [f64],
        source: &str,
    ) -> Result<Option<f64>> {
        let (names, width) = (&self.names, self.names.len());
        if r.len() != width {
            return Err(CliError::input(format!(
                "{source}: line {line}: {} fields, but line {} has {width}",
                r.len(),
                self.width_line
            )));
        }
        for (v, &c) in out.iter_mut().zip(&self.picked) {
            *v = if self.allow_missing {
                parse_sample(&r[c], source, line, c, &names[c])?
            } else {
                parse_field(&r[c], source, line, c, &names[c])?
            };
        }
        let Some(c) = self.time else {
            return Ok(None);
        };
        let t = parse_field(&r[c], source, line, c, &names[c])?;
        self.follow(line, t, source)?;
        Ok(Some(t))
    }

    /// Checks that time `t` of line `line` does not go back from the time
    /// before it, and counts a repeat.
    fn follow(&mut self, line: u64, t: f64, source: &str) -> Result<()> {
        if let (Some(prev), Some(c)) = (self.prev_time, self.time) {
            if t < prev {
                return Err(CliError::input(format!(
                    "{source}: line {line}, column {} ({:?}): time goes backwards: {t} after {prev}",
                    c + 1,
                    self.names[c]
                )));
            }
            // Loggers sometimes write a sample twice; that is reported, not refused.
            self.repeats += (t == prev) as usize;
        }
        self.prev_time = Some(t);
        Ok(())
    }
}

/// The rows of a table as they are read: the requested columns and the time.
struct Rows {
    cols: Vec<Vec<f64>>,
    time: Vec<f64>,
    /// The line and time of the first row, where there is a time column.
    first: Option<(u64, f64)>,
}

impl Rows {
    fn new(width: usize) -> Self {
        Rows {
            cols: vec![Vec::new(); width],
            time: Vec::new(),
            first: None,
        }
    }

    /// Parses and keeps the `pending` records, then the rest of `records`.
    fn take_all(
        &mut self,
        parser: &mut RowParser,
        records: &mut Records,
        rec: &mut StringRecord,
        pending: &[(u64, StringRecord)],
        source: &str,
    ) -> Result<()> {
        let mut row = vec![0.0; self.cols.len()];
        for (line, r) in pending {
            self.push(parser, *line, r, &mut row, source)?;
        }
        while let Some(line) = records.next(rec, source)? {
            self.push(parser, line, rec, &mut row, source)?;
        }
        Ok(())
    }

    /// Parses and keeps record `r` of line `line`; `row` is scratch space.
    fn push(
        &mut self,
        parser: &mut RowParser,
        line: u64,
        r: &StringRecord,
        row: &mut [f64],
        source: &str,
    ) -> Result<()> {
        let t = parser.parse(line, r, row, source)?;
        self.cols
            .iter_mut()
            .zip(&*row)
            .for_each(|(c, &v)| c.push(v));
        if let Some(t) = t {
            if self.time.is_empty() {
                self.first = Some((line, t));
            }
            self.time.push(t);
        }
        Ok(())
    }

    /// Appends the rows of the block that follows; `parser` has parsed every
    /// row so far and checks the block's first time against its last.
    fn append(
        &mut self,
        block: Rows,
        parser: &mut RowParser,
        repeats: usize,
        source: &str,
    ) -> Result<()> {
        if let Some((line, t)) = block.first {
            parser.follow(line, t, source)?;
            parser.prev_time = block.time.last().copied();
            parser.repeats += repeats;
        }
        self.cols
            .iter_mut()
            .zip(&block.cols)
            .for_each(|(c, b)| c.extend_from_slice(b));
        self.time.extend_from_slice(&block.time);
        Ok(())
    }
}

/// Reads rows: the already-read `pending` records, then the rest of `records`.
fn read_rows(
    source: &str,
    names: Vec<String>,
    records: &mut Records,
    rec: &mut StringRecord,
    pending: &[(u64, StringRecord)],
    req: &Request,
) -> Result<Table> {
    let mut parser = RowParser::new(names, pending[0].0, req, source)?;
    let mut rows = Rows::new(parser.picked.len());
    rows.take_all(&mut parser, records, rec, pending, source)?;
    finish_table(source, parser, rows, req)
}

/// The table of the rows read by `parser`.
fn finish_table(source: &str, parser: RowParser, rows: Rows, req: &Request) -> Result<Table> {
    let Rows {
        mut cols, mut time, ..
    } = rows;
    // A vector grown by doubling holds up to twice its length; the columns
    // live through the whole computation, so give the slack back.
    cols.iter_mut().for_each(Vec::shrink_to_fit);
    time.shrink_to_fit();
    let time_repeats = parser.repeats;
    let names = &parser.names;
    let time = parser.time.map(|c| Column {
        name: names[c].clone(),
        values: time,
    });
    // The median step, found once for the rate and the jitter.
    let steps = time
        .as_ref()
        .filter(|t| t.values.len() >= 2)
        .map(|t| (t, median_dt(&t.values)));
    let (fs, fs_source) = rate_of_steps(req.fs, steps, source)?;
    let time_jitter = steps.map_or(0.0, |(t, med)| jitter(&t.values, med));
    Ok(Table {
        source: source.to_string(),
        columns: parser
            .picked
            .iter()
            .zip(cols)
            .map(|(&c, values)| Column {
                name: names[c].clone(),
                values,
            })
            .collect(),
        time,
        fs,
        fs_source,
        time_jitter,
        time_repeats,
    })
}

/// A row of a table read by [`RowReader`].
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    /// Its 1-based line in the input.
    pub line: u64,
    /// Its time column: the value and the field as written (trimmed).
    pub time: Option<(f64, &'a str)>,
}

/// A table read one row at a time, as the rows arrive (`iemd stream`): the
/// rules of [`read_table`] for the format, the header, the columns and the
/// time column, and the same messages, except that every line is a row (the
/// one-line-as-one-column rule needs the whole input). Nothing is read beyond
/// the row asked for; memory is one record.
pub struct RowReader {
    source: String,
    records: Records,
    rec: StringRecord,
    first: Option<(u64, StringRecord)>,
    parser: RowParser,
}

impl RowReader {
    /// Opens `place` and reads up to its first data row (waiting for it on a
    /// pipe), which finds the columns of `req`.
    pub fn open(place: &Place, req: &Request) -> Result<RowReader> {
        let source = place.name();
        let head = read_head(place, open(place)?, req)?;
        let parser = RowParser::new(head.names, head.first.0, req, &source)?;
        Ok(RowReader {
            source,
            records: head.records,
            rec: head.rec,
            first: Some(head.first),
            parser,
        })
    }

    /// The input's name in messages.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The names of the requested columns, in the order requested.
    pub fn column_names(&self) -> Vec<&str> {
        let names = &self.parser.names;
        self.parser.picked.iter().map(|&c| &*names[c]).collect()
    }

    /// The name of the time column, if there is one.
    pub fn time_name(&self) -> Option<&str> {
        self.parser.time.map(|c| &*self.parser.names[c])
    }

    /// Reads the next row: its requested columns into `values` (one each);
    /// None at the end of the input.
    pub fn next_row(&mut self, values: &mut [f64]) -> Result<Option<Row<'_>>> {
        let line = match self.first.take() {
            Some((line, r)) => {
                self.rec = r;
                line
            }
            None => match self.records.next(&mut self.rec, &self.source)? {
                Some(line) => line,
                None => return Ok(None),
            },
        };
        let t = self.parser.parse(line, &self.rec, values, &self.source)?;
        let time = match (t, self.parser.time) {
            (Some(t), Some(c)) => Some((t, self.rec[c].trim())),
            _ => None,
        };
        Ok(Some(Row { line, time }))
    }
}

/// The sampling rate: `--fs`, else 1 / median(dt) of the time column, else the default.
pub fn rate(fs: Option<f64>, time: Option<&Column>, source: &str) -> Result<(f64, FsSource)> {
    let steps = time
        .filter(|t| t.values.len() >= 2)
        .map(|t| (t, median_dt(&t.values)));
    rate_of_steps(fs, steps, source)
}

/// [`rate`], given the time column with its median step where it has two
/// times or more.
fn rate_of_steps(
    fs: Option<f64>,
    time: Option<(&Column, f64)>,
    source: &str,
) -> Result<(f64, FsSource)> {
    if let Some(fs) = fs {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(CliError::input(format!(
                "--fs {fs}: the sampling rate must be a finite number of Hz greater than 0"
            )));
        }
        return Ok((fs, FsSource::Option));
    }
    match time {
        Some((t, median_dt)) => {
            let fs = 1.0 / median_dt;
            if fs.is_finite() && fs > 0.0 {
                Ok((fs, FsSource::TimeColumn))
            } else {
                Err(CliError::input(format!(
                    "{source}: time column {:?} gives no usable sampling rate; give --fs",
                    t.name
                )))
            }
        }
        _ => Ok((DEFAULT_FS, FsSource::Default)),
    }
}

fn median_dt(t: &[f64]) -> f64 {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = dt.len() / 2;
    let (_, m, _) = dt.select_nth_unstable_by(mid, f64::total_cmp);
    *m
}

/// Largest relative deviation of a time step from the median step.
/// `med` is the median step.
fn jitter(t: &[f64], med: f64) -> f64 {
    if t.len() < 3 {
        return 0.0;
    }
    t.windows(2)
        .map(|w| ((w[1] - w[0]) - med).abs() / med)
        .fold(0.0, f64::max)
}

/// Refuses an output that would overwrite the input.
/// Checks the outputs of a command that writes a table and maybe a report:
/// neither may be the input, and they may not be the same place.
pub fn check_outputs(input: &Place, output: &Place, report: Option<&Place>) -> Result<()> {
    check_not_input(output, input, "-o")?;
    check_dir(output, "-o")?;
    if let Some(r) = report {
        check_not_input(r, input, "--json")?;
        check_dir(r, "--json")?;
        if *r == Place::Std && *output == Place::Std {
            return Err(CliError::input(
                "-o - and --json - cannot both use standard output",
            ));
        }
        if r == output {
            return Err(CliError::input("-o and --json name the same file"));
        }
    }
    Ok(())
}

/// Refuses, before any work, an output whose directory does not exist.
pub fn check_dir(output: &Place, what: &str) -> Result<()> {
    if let Place::File(p) = output {
        let dir = match p.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if !dir.is_dir() {
            return Err(CliError::input(format!(
                "{what} {}: no directory {}",
                p.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

/// Warns on standard error about a jittering or repeating time column (unless `--quiet`).
pub fn warn_about_time(table: &Table) {
    if table.time_jitter > 0.05 {
        crate::progress::warn(&format!(
            "{}: time steps deviate from the median by up to {:.0}%; using fs = {} Hz",
            table.source,
            100.0 * table.time_jitter,
            table.fs
        ));
    }
    if table.time_repeats > 0 {
        crate::progress::warn(&format!(
            "{}: {} rows repeat the previous row's time",
            table.source, table.time_repeats
        ));
    }
}

pub fn check_not_input(output: &Place, input: &Place, what: &str) -> Result<()> {
    match (output, input) {
        (Place::File(o), Place::File(i)) if same_file(o, i) => Err(CliError::input(format!(
            "{what} {} is the input file; refusing to overwrite it",
            o.display()
        ))),
        _ => Ok(()),
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => a == b,
    }
}

/// Writes to standard output, or to a temporary file in the target's directory
/// that is renamed over the target once `write` has succeeded.
pub fn write_atomic(
    target: &Place,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<()> {
    Pending::reserve(target)?.commit(write)
}

/// Temporary files not yet renamed over their targets: removed by the signal
/// handler, since a process ended by a signal runs no destructors.
static TEMPORARIES: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// On SIGINT, SIGTERM or SIGHUP: remove the temporary files, then exit with
/// 128 + the signal number, as a shell reports a process killed by it. Targets
/// are only ever replaced by a rename, so they are either as before or complete.
#[cfg(unix)]
pub fn clean_up_on_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            if let Ok(list) = TEMPORARIES.lock() {
                for p in list.iter() {
                    let _ = std::fs::remove_file(p);
                }
            }
            std::process::exit(128 + sig);
        }
    });
}

#[cfg(not(unix))]
pub fn clean_up_on_signals() {}

/// An output whose temporary file exists already (taken before the work, so
/// an unwritable directory is found at once); [`Pending::commit`] writes it and
/// renames it over the target. Dropped without a commit, it leaves nothing.
pub struct Pending {
    target: Place,
    tmp: Option<tempfile::NamedTempFile>,
}

impl Pending {
    pub fn reserve(target: &Place) -> Result<Pending> {
        let Place::File(path) = target else {
            return Ok(Pending {
                target: Place::Std,
                tmp: None,
            });
        };
        let name = path.display();
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        // Registered while the lock is held, so a signal never misses the file.
        let mut list = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
        let tmp = tempfile::Builder::new()
            .prefix(".iemd-")
            .tempfile_in(dir)
            .map_err(|e| {
                // tempfile adds the temporary name, which the user never gave.
                let e = e.to_string();
                let e = e.split(" at path ").next().unwrap_or_default();
                CliError::input(format!(
                    "{name}: cannot create a file in {}: {e}",
                    dir.display()
                ))
            })?;
        list.push(tmp.path().to_path_buf());
        Ok(Pending {
            target: target.clone(),
            tmp: Some(tmp),
        })
    }

    pub fn commit(mut self, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<()> {
        let (Place::File(path), Some(mut tmp)) = (self.target.clone(), self.tmp.take()) else {
            let mut out = BufWriter::new(io::stdout().lock());
            return match write(&mut out).and_then(|()| out.flush()) {
                Ok(()) => Ok(()),
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
                Err(e) => Err(CliError::internal(format!("standard output: {e}"))),
            };
        };
        let name = path.display();
        let tmp_path = tmp.path().to_path_buf();
        let result = (|| {
            {
                let mut out = BufWriter::new(tmp.as_file_mut());
                write(&mut out)
                    .and_then(|()| out.flush())
                    .map_err(|e| CliError::internal(format!("{name}: write failed: {e}")))?;
            }
            set_mode(tmp.as_file(), &path);
            let mut list = TEMPORARIES.lock().unwrap_or_else(|e| e.into_inner());
            list.retain(|p| *p != tmp_path);
            tmp.persist(&path)
                .map_err(|e| CliError::input(format!("{name}: cannot write: {}", e.error)))?;
            Ok(())
        })();
        forget(&tmp_path);
        result
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        // The NamedTempFile removes its file; the list forgets it.
        if let Some(tmp) = self.tmp.take() {
            let p = tmp.path().to_path_buf();
            drop(tmp);
            forget(&p);
        }
    }
}

fn forget(p: &Path) {
    if let Ok(mut list) = TEMPORARIES.lock() {
        list.retain(|q| q != p);
    }
}

/// Temporary files are private (0600); give the result ordinary permissions,
/// those of the file it replaces when there is one.
#[cfg(unix)]
fn set_mode(f: &File, target: &Path) {
    use std::os::unix::fs::PermissionsExt;
    let mode = std::fs::metadata(target).map_or(0o644, |m| m.permissions().mode());
    let _ = f.set_permissions(std::fs::Permissions::from_mode(mode));
}

#[cfg(not(unix))]
fn set_mode(_: &File, _: &Path) {}

/// Writes a JSON report, pretty-printed, with a final newline.
pub fn write_json(out: &mut dyn Write, value: &impl serde::Serialize) -> io::Result<()> {
    serde_json::to_writer_pretty(&mut *out, value)?;
    writeln!(out)
}

/// Writes a CSV table: a header line, then one line per sample.
pub fn write_csv(out: &mut dyn Write, header: &[&str], columns: &[&[f64]]) -> io::Result<()> {
    let n = columns.first().map_or(0, |c| c.len());
    write_csv_blocks(out, header, n, &mut |k, start, buf| {
        buf.copy_from_slice(&columns[k][start..start + buf.len()]);
        Ok(())
    })
}

/// What [`write_csv_blocks`] calls to fill a block: (column, first row, buffer).
pub type FillColumn<'a> = &'a mut dyn FnMut(usize, usize, &mut [f64]) -> io::Result<()>;

/// Rows written per block by [`write_csv_blocks`].
const ROWS_PER_BLOCK: usize = 65_536;

/// [`write_csv`] of `n` rows whose columns (one per header name) are not held
/// in memory: `fill(column, start, buf)` puts the column's values
/// `start..start + buf.len()` into `buf`, a block of rows at a time.
pub fn write_csv_blocks(
    out: &mut dyn Write,
    header: &[&str],
    n: usize,
    fill: FillColumn,
) -> io::Result<()> {
    {
        let mut w = csv::Writer::from_writer(&mut *out);
        w.write_record(header).map_err(io::Error::other)?;
        w.flush()?;
    }
    let mut bufs = vec![vec![0.0; ROWS_PER_BLOCK.min(n)]; header.len()];
    let mut line = String::new();
    for start in (0..n).step_by(ROWS_PER_BLOCK) {
        let len = ROWS_PER_BLOCK.min(n - start);
        for (k, b) in bufs.iter_mut().enumerate() {
            fill(k, start, &mut b[..len])?;
        }
        for i in 0..len {
            line.clear();
            for (k, c) in bufs.iter().enumerate() {
                if k > 0 {
                    line.push(',');
                }
                use std::fmt::Write as _;
                let _ = write!(line, "{}", c[i]);
            }
            line.push('\n');
            out.write_all(line.as_bytes())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(name: &str, text: &str, req: &Request) -> Result<Table> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        read_table(&Place::File(p), req)
    }

    #[test]
    fn header_time_column_and_rate() {
        let t = read(
            "a.csv",
            "Time (s),gx,gy\n0,1,2\n0.01,3,4\n0.02,5,6\n",
            &Request::default(),
        )
        .unwrap();
        assert_eq!(t.columns[0].name, "gx");
        assert_eq!(t.columns[0].values, vec![1.0, 3.0, 5.0]);
        assert_eq!(t.time.as_ref().unwrap().name, "Time (s)");
        assert!((t.fs - 100.0).abs() < 1e-9);
        assert_eq!(t.fs_source, FsSource::TimeColumn);
    }

    #[test]
    fn padded_fields_are_trimmed_where_read() {
        // Spaces around names, samples and times (as spreadsheets export
        // them): the same table as without, and a bad value is shown trimmed.
        let t = read(
            "p.csv",
            " time , gx \n 0 , 1 \n0.01,  3\n 0.02 ,5\n",
            &Request::default(),
        )
        .unwrap();
        assert_eq!(t.columns[0].name, "gx");
        assert_eq!(t.columns[0].values, vec![1.0, 3.0, 5.0]);
        assert_eq!(t.time.as_ref().unwrap().values, vec![0.0, 0.01, 0.02]);
        let e = read("q.csv", "time,gx\n0, 1\n0.01,  4x \n", &Request::default()).unwrap_err();
        assert!(
            e.to_string()
                .ends_with("line 3, column 2 (\"gx\"): \"4x\" is not a number"),
            "{e}"
        );
    }

    #[test]
    fn whitespace_headerless_and_index() {
        let req = Request {
            columns: vec![ColumnSpec::parse("2")],
            ..Request::default()
        };
        let t = read("a.txt", "1  2\n3\t4\n\n# note\n5 6\n", &req).unwrap();
        assert_eq!(t.columns[0].name, "column_2");
        assert_eq!(t.columns[0].values, vec![2.0, 4.0, 6.0]);
        assert_eq!(t.fs_source, FsSource::Default);
    }

    #[test]
    fn byte_order_mark_and_crlf() {
        let t = read(
            "bom.csv",
            "\u{feff}time,gx\r\n0,1\r\n0.5,2\r\n1.0,3\r\n",
            &Request::default(),
        )
        .unwrap();
        assert_eq!(t.time.as_ref().unwrap().name, "time");
        assert_eq!(t.columns[0].values, vec![1.0, 2.0, 3.0]);
        assert!((t.fs - 2.0).abs() < 1e-12);
    }

    #[test]
    fn named_time_column() {
        let req = Request {
            time: Some(ColumnSpec::parse("stamp")),
            ..Request::default()
        };
        let t = read("s.csv", "stamp,gx\n0,1\n0.1,2\n0.2,3\n", &req).unwrap();
        assert_eq!(t.columns[0].name, "gx");
        assert!((t.fs - 10.0).abs() < 1e-9);
        // Without the option, "stamp" is an ordinary column and is the one decomposed.
        let t = read(
            "s.csv",
            "stamp,gx\n0,1\n0.1,2\n0.2,3\n",
            &Request::default(),
        )
        .unwrap();
        assert_eq!(t.columns[0].name, "stamp");
        assert!(t.time.is_none());
    }

    #[test]
    fn single_row_is_one_column() {
        let t = read("r.txt", "1 2 3 4 5\n", &Request::default()).unwrap();
        assert_eq!(t.columns[0].values, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    /// Reads `text` as file `name` block by block, with blocks of many
    /// sizes (down to a line each), and one record at a time: the same
    /// table, or the same error.
    fn same_in_blocks(name: &str, text: &[u8], req: &Request) -> Result<Table> {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        let place = Place::File(p);
        let whole = read_from(&place, open(&place).unwrap(), req);
        for (first, block) in [(1, 1), (8, 3), (20, 7), (64, 16), (FIRST_BLOCK, BLOCK)] {
            let got = read_table_in_blocks(&place, req, first, block);
            match (&whole, &got) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.columns.len(), b.columns.len());
                    for (x, y) in a.columns.iter().zip(&b.columns) {
                        assert_eq!(x.name, y.name);
                        assert_eq!(
                            x.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                            y.values.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                            "blocks of {block} bytes"
                        );
                    }
                    let times =
                        |t: &Table| t.time.as_ref().map(|c| (c.name.clone(), c.values.clone()));
                    assert_eq!(times(a), times(b));
                    assert_eq!((a.fs, a.fs_source), (b.fs, b.fs_source));
                    assert_eq!(a.time_jitter.to_bits(), b.time_jitter.to_bits());
                    assert_eq!(a.time_repeats, b.time_repeats, "blocks of {block} bytes");
                }
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "blocks of {block} bytes")
                }
                _ => panic!(
                    "blocks of {block} bytes: {:?} against {:?}",
                    whole.as_ref().err(),
                    got.as_ref().err()
                ),
            }
        }
        whole
    }

    #[test]
    fn blocks_read_the_same_table_as_one_record_at_a_time() {
        let mut text = String::from("# logged by a test\n\ntime,gx,gy\n");
        for i in 0..300 {
            // A repeated time every 37 rows, comments and blank lines between rows.
            let t = (i - (i % 37 == 5) as i32) as f64 * 0.01;
            text += &format!("{t},{},{}\n", (i as f64 * 0.37).sin(), i);
            if i % 53 == 0 {
                text += "# a note\n";
            }
            if i % 71 == 0 {
                text += "\n";
            }
        }
        let t = same_in_blocks("a.csv", text.as_bytes(), &Request::default()).unwrap();
        assert_eq!(t.columns[0].values.len(), 300);
        assert_eq!(t.time_repeats, 8);
        let req = Request {
            columns: vec![ColumnSpec::parse("gy"), ColumnSpec::parse("2")],
            ..Request::default()
        };
        let t = same_in_blocks("a.csv", text.as_bytes(), &req).unwrap();
        assert_eq!(t.columns[0].values[299], 299.0);
        // Windows line ends, a tab-separated file, no header.
        same_in_blocks(
            "b.csv",
            text.replace('\n', "\r\n").as_bytes(),
            &Request::default(),
        )
        .unwrap();
        same_in_blocks(
            "c.tsv",
            text.replace(',', "\t").as_bytes(),
            &Request::default(),
        )
        .unwrap();
        let headerless: String = (0..200).map(|i| format!("{i},{}\n", i * 2)).collect();
        let t = same_in_blocks("d.csv", headerless.as_bytes(), &Request::default()).unwrap();
        assert_eq!(t.columns[0].name, "column_1");
        // A quoted field holding a newline far from the start: the whole
        // file is read again.
        let quoted = format!("{headerless}5,\"a\nb\"\n6,7\n");
        let t = same_in_blocks("e.csv", quoted.as_bytes(), &Request::default()).unwrap();
        assert_eq!(t.columns[0].values[200..], [5.0, 6.0]);
        // Missing values where they are allowed.
        let gappy: String = text
            .lines()
            .enumerate()
            .map(|(k, l)| match l.split(',').collect::<Vec<_>>()[..] {
                [t, _, i] if k % 10 == 5 => format!("{t},,{i}\n"),
                _ => format!("{l}\n"),
            })
            .collect();
        let req = Request {
            allow_missing: true,
            ..Request::default()
        };
        let t = same_in_blocks("f.csv", gappy.as_bytes(), &req).unwrap();
        assert!(t.columns[0].values.iter().any(|v| v.is_nan()));
    }

    #[test]
    fn blocks_give_the_same_errors_at_the_same_lines() {
        let rows: Vec<String> = (0..400)
            .map(|i| format!("{},{}", i as f64 * 0.01, i))
            .collect();
        let table = |rows: &[String]| format!("time,gx\n{}\n", rows.join("\n")).into_bytes();
        // The message for the rows with `edits` (row index, new text) made;
        // row i is line i + 2.
        let error_with = |name: &str, edits: &[(usize, &str)]| {
            let mut edited = rows.clone();
            for &(i, text) in edits {
                edited[i] = text.into();
            }
            same_in_blocks(name, &table(&edited), &Request::default())
                .unwrap_err()
                .to_string()
        };
        let e = error_with("a.csv", &[(350, "3.5,x")]);
        assert!(e.contains("line 352, column 2"), "{e}");
        let e = error_with("b.csv", &[(300, "2.5,1")]);
        assert!(
            e.contains("line 302, column 1 (\"time\"): time goes backwards"),
            "{e}"
        );
        let e = error_with("c.csv", &[(380, "3.8")]);
        assert!(e.contains("line 382: 1 fields, but line 2 has 2"), "{e}");
        // Two faults: the first is named, whatever the blocks.
        let e = error_with("d.csv", &[(300, "2.5,1"), (390, "3.9,y"), (200, "2.0,z")]);
        assert!(e.contains("line 202"), "{e}");
        let mut bytes = table(&rows);
        let at = bytes.len() - 20;
        bytes[at] = 0xff;
        let e = same_in_blocks("e.csv", &bytes, &Request::default()).unwrap_err();
        assert!(e.to_string().contains("not UTF-8 text"), "{e}");
        // A header and nothing after it but comments; comments only.
        let e = same_in_blocks("f.csv", b"time,gx\n# a\n# b\n", &Request::default()).unwrap_err();
        assert!(e.to_string().contains("no data rows follow"), "{e}");
        same_in_blocks("g.csv", b"# a\n\n# b\n", &Request::default()).unwrap_err();
    }

    #[test]
    fn errors_name_line_and_column() {
        // Only the chosen columns (and the time column) are parsed.
        assert!(read("b.csv", "a,b\n1,2\n3,x\n", &Request::default()).is_ok());
        let req = Request {
            columns: vec![ColumnSpec::parse("b")],
            ..Request::default()
        };
        let e = read("b.csv", "a,b\n1,2\n3,x\n", &req)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "{}: line 3, column 2 (\"b\"): \"x\" is not a number",
                e.split(':').next().unwrap()
            )
        );
        let e = read("c.csv", "t,b\n1,2\n0.5,3\n", &Request::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3, column 1 (\"t\"): time goes backwards"),
            "{e}"
        );
        let e = read("d.csv", "a,b\n1,2\n3\n", &Request::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3: 1 fields, but line 2 has 2"), "{e}");
    }
}
