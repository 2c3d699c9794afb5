//! The TrueType font of the charts' text, read once from the system and registered with plotters
//! as `sans-serif` (normal, and bold when the bold face sits beside it).

use crate::ChartError;
use plotters::style::{register_font, FontStyle};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Names another font file instead of the system's DejaVu Sans.
const FONT_ENV: &str = "SKILLCHAIN_FONT";

/// Where DejaVu Sans lives on Debian/Ubuntu (`fonts-dejavu-core`), Arch and Fedora.
const CANDIDATES: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];

/// Registers the font on first use; every later call returns the first call's outcome.
pub fn ensure_registered() -> Result<(), ChartError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            let candidates: Vec<PathBuf> = match std::env::var_os(FONT_ENV) {
                Some(path) => vec![PathBuf::from(path)],
                None => CANDIDATES.iter().map(PathBuf::from).collect(),
            };
            let path = find_font(&candidates)?;
            register(path, FontStyle::Normal)?;
            let bold = path.with_file_name("DejaVuSans-Bold.ttf");
            if bold.is_file() {
                register(&bold, FontStyle::Bold)?;
            }
            Ok(())
        })
        .clone()
        .map_err(ChartError::Font)
}

fn find_font(candidates: &[PathBuf]) -> Result<&PathBuf, String> {
    candidates.iter().find(|p| p.is_file()).ok_or_else(|| {
        let looked: Vec<String> = candidates.iter().map(|p| p.display().to_string()).collect();
        format!(
            "no font for the charts' text: {} not found (install fonts-dejavu-core, \
             or set {FONT_ENV} to a .ttf file)",
            looked.join(", ")
        )
    })
}

fn register(path: &Path, style: FontStyle) -> Result<(), String> {
    let bytes = read_font(path)?;
    // plotters keeps fonts for the life of the process; this happens once per face.
    register_font("sans-serif", style, Box::leak(bytes.into_boxed_slice()))
        .map_err(|_| format!("{} is not a TrueType/OpenType font", path.display()))
}

fn read_font(path: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(path).map_err(|e| format!("cannot read the font {}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_font_is_named() {
        let e = find_font(&[PathBuf::from("/nowhere/DejaVuSans.ttf")]).unwrap_err();
        assert_eq!(
            e,
            "no font for the charts' text: /nowhere/DejaVuSans.ttf not found \
             (install fonts-dejavu-core, or set SKILLCHAIN_FONT to a .ttf file)"
        );
        let e = read_font(Path::new("/nowhere/DejaVuSans.ttf")).unwrap_err();
        assert!(
            e.starts_with("cannot read the font /nowhere/DejaVuSans.ttf"),
            "{e}"
        );
    }

    #[test]
    fn the_system_font_registers() {
        ensure_registered().unwrap();
    }
}
