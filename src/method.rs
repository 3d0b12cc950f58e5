//! The seed paper's pre-processing methods for 3D (inverted) markers in turbid water, as a
//! choice made before detection, and the rule that picks the iterative method's threshold.

use crate::Error;

/// Pre-processing applied before marker detection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// Detect on the gray image as it is.
    #[default]
    None,
    /// CLAHE (clip 2.0, 8×8 tiles), invert, min/max normalise to 0..255, 3×3 box blur.
    Clahe,
    /// Min/max normalise to 0..255, invert.
    Normalize,
    /// For t = 0, 5, …, 255: inverse binary threshold at t, 3×3 box blur, detect; keep the t
    /// with the most markers (chosen by [`Select`]).
    Iterative,
    /// seamark's method for turbid, fouled frames ([`crate::underwater`]): the candidate search
    /// on the gray image, its CLAHE and global thresholds, in both polarities; detections fused
    /// by place with id votes and verified on the gray image.
    Underwater,
}

impl Method {
    /// The CLI / JSON name: `none`, `clahe`, `normalize`, `iterative`, `underwater`.
    pub fn name(self) -> &'static str {
        match self {
            Method::None => "none",
            Method::Clahe => "clahe",
            Method::Normalize => "normalize",
            Method::Iterative => "iterative",
            Method::Underwater => "underwater",
        }
    }

    /// Parses a name (case-insensitive).
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "none" => Ok(Method::None),
            "clahe" => Ok(Method::Clahe),
            "normalize" | "normalise" => Ok(Method::Normalize),
            "iterative" => Ok(Method::Iterative),
            "underwater" => Ok(Method::Underwater),
            _ => Err(Error::InvalidArgument(format!(
                "unknown method `{s}`: expected none, clahe, normalize, iterative or underwater"
            ))),
        }
    }
}

/// How the iterative method chooses among thresholds that give the most markers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Select {
    /// The paper's rule: the first (lowest) t reaching the maximum count. This t lies at the edge
    /// of the working range, where corners are least accurate.
    #[default]
    First,
    /// The middle of the longest run of consecutive thresholds at the maximum (the lower middle
    /// for an even run, the first run on ties): the centre of the working range.
    Middle,
}

impl Select {
    /// The CLI name: `first`, `middle`.
    pub fn name(self) -> &'static str {
        match self {
            Select::First => "first",
            Select::Middle => "middle",
        }
    }

    /// Parses a name (case-insensitive).
    pub fn parse(s: &str) -> Result<Self, Error> {
        match s.trim().to_ascii_lowercase().as_str() {
            "first" => Ok(Select::First),
            "middle" => Ok(Select::Middle),
            _ => Err(Error::InvalidArgument(format!(
                "unknown selection `{s}`: expected first or middle"
            ))),
        }
    }
}

/// The thresholds of the iterative method: 0, 5, …, 255.
pub const ITERATIVE_THRESHOLDS: [u8; 52] = {
    let mut t = [0u8; 52];
    let mut i = 0;
    while i < 52 {
        t[i] = (i * 5) as u8;
        i += 1;
    }
    t
};

/// The index (into `counts`) that `select` picks; `None` for an empty slice.
pub fn select_index(counts: &[usize], select: Select) -> Option<usize> {
    let best = *counts.iter().max()?;
    match select {
        Select::First => counts.iter().position(|&c| c == best),
        Select::Middle => {
            let (mut run_start, mut run_len) = (0, 0);
            let mut i = 0;
            while i < counts.len() {
                if counts[i] == best {
                    let start = i;
                    while i < counts.len() && counts[i] == best {
                        i += 1;
                    }
                    if i - start > run_len {
                        run_start = start;
                        run_len = i - start;
                    }
                } else {
                    i += 1;
                }
            }
            Some(run_start + (run_len - 1) / 2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds() {
        assert_eq!(ITERATIVE_THRESHOLDS[0], 0);
        assert_eq!(ITERATIVE_THRESHOLDS[51], 255);
        assert!(ITERATIVE_THRESHOLDS.windows(2).all(|w| w[1] - w[0] == 5));
    }

    #[test]
    fn selection_rules() {
        let c = [0, 1, 3, 3, 2, 3, 3, 3, 3, 0];
        assert_eq!(select_index(&c, Select::First), Some(2));
        // longest run at 3 is indices 5..=8 (length 4): lower middle is 6
        assert_eq!(select_index(&c, Select::Middle), Some(6));
        // ties between equal runs: the first
        assert_eq!(select_index(&[2, 2, 0, 2, 2], Select::Middle), Some(0));
        assert_eq!(select_index(&[0, 0, 0], Select::First), Some(0));
        assert_eq!(select_index(&[0, 0, 0], Select::Middle), Some(1));
        assert_eq!(select_index(&[], Select::Middle), None);
    }

    #[test]
    fn names_round_trip() {
        for m in [
            Method::None,
            Method::Clahe,
            Method::Normalize,
            Method::Iterative,
            Method::Underwater,
        ] {
            assert_eq!(Method::parse(m.name()).unwrap(), m);
        }
        for s in [Select::First, Select::Middle] {
            assert_eq!(Select::parse(s.name()).unwrap(), s);
        }
        assert!(
            Method::parse("sharpen")
                .unwrap_err()
                .to_string()
                .contains("iterative")
        );
    }
}
