//! `seamark dictionaries [NAME]`.

use super::CliError;
use seamark::PredefinedDictionary;
use std::io::Write;
use std::process::ExitCode;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print this dictionary's markers (id and bit rows, 1 = white) instead of the list.
    /// OpenCV's name (DICT_6X6_250) or the short form (6x6_250), case-insensitive.
    name: Option<String>,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let mut out = std::io::stdout().lock();
    match args.name {
        None => {
            writeln!(
                out,
                "{:<22} {:<18} {:>4} {:>7} {:>15}",
                "OPENCV NAME", "SHORT NAME", "SIZE", "MARKERS", "CORRECTION BITS"
            )?;
            for d in PredefinedDictionary::ALL {
                let dict = d.get();
                writeln!(
                    out,
                    "{:<22} {:<18} {:>4} {:>7} {:>15}",
                    d.name(),
                    d.short_name(),
                    format!("{0}x{0}", dict.marker_size()),
                    dict.len(),
                    dict.max_correction_bits()
                )?;
            }
        }
        Some(name) => {
            let d = PredefinedDictionary::from_name(&name)?;
            let dict = d.get();
            let n = dict.marker_size();
            writeln!(
                out,
                "# {} ({}x{}, {} markers, max correction bits {})",
                d.name(),
                n,
                n,
                dict.len(),
                dict.max_correction_bits()
            )?;
            for id in 0..dict.len() {
                let bits = dict.marker_bits(id, 0);
                let rows: Vec<String> = bits
                    .chunks(n)
                    .map(|r| r.iter().map(|b| char::from(b'0' + b)).collect())
                    .collect();
                writeln!(out, "{id} {}", rows.join(" "))?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
