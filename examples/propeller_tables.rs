//! Writes the shipped Wageningen B-series propeller tables (`data/propellers/*.csv`) from the
//! regression in `robosalmon::model::propeller`, into the folder given:
//!
//! ```sh
//! cargo run --release --example propeller_tables -- data/propellers
//! ```
//!
//! A developer's tool for when the regression or the table grid changes: the test
//! `shipped_tables_are_the_b_series_curves` then fails until the files are rewritten with it.
//! Each file is written whole through a temporary file and a rename.

use std::path::PathBuf;
use std::process::ExitCode;

use robosalmon::model::propeller::{b_series_table_csv, SHIPPED_B_SERIES};

fn main() -> ExitCode {
    let mut args = std::env::args_os().skip(1);
    let (Some(dir), None) = (args.next(), args.next()) else {
        eprintln!("usage: cargo run --release --example propeller_tables -- FOLDER (the tables go into FOLDER, e.g. data/propellers)");
        return ExitCode::from(2);
    };
    let dir = PathBuf::from(dir);
    if !dir.is_dir() {
        eprintln!("{}: not a folder", dir.display());
        return ExitCode::FAILURE;
    }
    for (file, pd, ae) in SHIPPED_B_SERIES {
        let path = dir.join(file);
        let tmp = dir.join(format!(".{file}.tmp~"));
        let written = std::fs::write(&tmp, b_series_table_csv(pd, ae))
            .and_then(|()| std::fs::rename(&tmp, &path));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            eprintln!("{}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        eprintln!("wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
