//! Any bytes as the `links` input CSV, evaluated with the paper's scenario: either every
//! output cell is a finite number and the row count is the one returned, or the input is
//! refused and no output file exists.
#![no_main]

use std::path::PathBuf;
use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use skyhaul::Scenario;

/// A private folder for the input and output files, on tmpfs where there is one.
fn dir() -> &'static tempfile::TempDir {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        tempfile::tempdir_in("/dev/shm")
            .or_else(|_| tempfile::tempdir())
            .unwrap()
    })
}

fuzz_target!(|data: &[u8]| {
    let (input, out): (PathBuf, PathBuf) =
        (dir().path().join("in.csv"), dir().path().join("out.csv"));
    std::fs::write(&input, data).unwrap();
    let _ = std::fs::remove_file(&out);
    match skyhaul::export::links(&Scenario::paper(), &input, &out) {
        Ok(n) => {
            let mut rd = csv::Reader::from_path(&out).unwrap();
            let mut rows = 0;
            for rec in rd.records() {
                let rec = rec.unwrap();
                for cell in rec.iter() {
                    let v: f64 = cell
                        .trim()
                        .parse()
                        .unwrap_or_else(|_| panic!("output cell {cell:?} is not a number"));
                    assert!(v.is_finite(), "output cell {cell:?} is not finite");
                }
                rows += 1;
            }
            assert_eq!(rows, n);
        }
        Err(_) => assert!(!out.exists(), "a refused input left {}", out.display()),
    }
});
