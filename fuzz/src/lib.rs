//! The bodies of the fuzz targets, shared by the libFuzzer binaries
//! (`fuzz_targets/`) and the stable driver (`examples/stable_driver.rs`).
//! Each takes arbitrary bytes and must return without panicking; an error
//! for bad input is the expected outcome, a panic is a bug.

use arbitrary::{Arbitrary, Unstructured};
use iemd_cli::io::{ColumnSpec, Place, Request, decode_text, parse_table};
use iemd_core::{Config, Scheme};

/// The table reader on arbitrary bytes: decoding (byte-order mark, UTF-8),
/// delimiter and header detection, columns by name and index, time column.
/// The first byte chooses the file name (delimiter by extension) and the
/// request; the rest is the file.
pub fn csv_reader(data: &[u8]) {
    let Some((&sel, body)) = data.split_first() else {
        return;
    };
    let name = ["in.csv", "in.tsv", "in.txt", "-"][(sel & 3) as usize];
    let columns = match (sel >> 2) & 3 {
        0 => vec![],
        1 => vec![ColumnSpec::Index(1 + (sel >> 4) as usize % 4)],
        2 => vec![ColumnSpec::Name("gx".into()), ColumnSpec::Index(2)],
        _ => vec![ColumnSpec::Name("b".into())],
    };
    let req = Request {
        columns,
        fs: (sel & 0x40 != 0).then_some(100.0),
        time: (sel & 0x80 != 0).then_some(ColumnSpec::Index(1)),
        allow_missing: sel & 0x20 != 0,
    };
    let place = Place::parse(name);
    let Ok(text) = decode_text(&place.name(), body.to_vec()) else {
        return;
    };
    if let Ok(t) = parse_table(&place, &text, &req) {
        // What a successful read promises.
        assert!(t.fs.is_finite() && t.fs > 0.0);
        let n = t.columns[0].values.len();
        assert!(t.columns.iter().all(|c| c.values.len() == n));
        if !req.allow_missing {
            assert!(
                t.columns
                    .iter()
                    .flat_map(|c| &c.values)
                    .all(|v| v.is_finite())
            );
        }
    }
}

/// A denoiser input: samples, scheme and the options most likely to meet
/// edge cases. Series longer than `MAX_SAMPLES` are cut (the cost of one run
/// grows with N).
#[derive(Debug, Arbitrary)]
pub struct DenoiseInput {
    pub samples: Vec<f64>,
    pub scheme: u8,
    pub smoother: bool,
    pub ar_max_order: u8,
    pub fill_gaps: Option<u8>,
    pub max_siftings: u8,
    pub fs: f64,
}

pub const MAX_SAMPLES: usize = 1500;

/// `denoise` on arbitrary f64 sequences (NaN, inf, subnormals, huge values
/// included), every scheme and a few options.
pub fn denoise(data: &[u8]) {
    if let Ok(inp) = DenoiseInput::arbitrary(&mut Unstructured::new(data)) {
        denoise_input(inp);
    }
}

/// The checks of [`denoise`] on one decoded input.
pub fn denoise_input(inp: DenoiseInput) {
    let mut x = inp.samples;
    x.truncate(MAX_SAMPLES);
    let mut cfg = Config::default();
    cfg.denoise.scheme =
        [Scheme::Iemd, Scheme::Paper, Scheme::Emd, Scheme::Ar][inp.scheme as usize % 4];
    cfg.denoise.smoother = inp.smoother;
    cfg.denoise.ar_max_order = 1 + inp.ar_max_order as usize % 12;
    cfg.denoise.fill_gaps = inp.fill_gaps.map(usize::from);
    cfg.emd.max_siftings = 1 + inp.max_siftings as usize % 60;
    let fs = if inp.fs.is_finite() && inp.fs > 0.0 {
        inp.fs
    } else {
        100.0
    };
    match iemd_core::denoise(&x, fs, &cfg) {
        Ok(d) => {
            assert_eq!(d.denoised.len(), x.len());
            // Finite output is promised up to |x| ~ 1e154, where squares still fit.
            let max = x
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0f64, |m, v| m.max(v.abs()));
            if max < 1e150 {
                assert!(
                    d.denoised.iter().all(|v| v.is_finite()),
                    "non-finite output"
                );
            }
        }
        Err(e) => {
            // Errors are one line naming the problem.
            assert!(!e.to_string().is_empty());
        }
    }
    // The decomposition alone, on the same samples.
    if let Ok(d) = iemd_core::decompose(&x, &cfg.emd) {
        let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if scale < 1e300 {
            for (a, b) in d.reconstruct().iter().zip(&x) {
                assert!((a - b).abs() <= 1e-12 * scale, "reconstruction {a} vs {b}");
            }
        }
    }
}
