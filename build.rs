//! Compiles the bundled vehicle files (`vehicles/*.toml`, `vehicles/maps/*.toml`) into the
//! binary, so `evshadow replay FILE` without `--vehicle` works from any folder and after
//! `cargo install`. New files in `vehicles/` are picked up without touching code.

use std::fmt::Write as _;
use std::path::Path;

fn toml_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "toml"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

fn table(name: &str, files: &[std::path::PathBuf]) -> String {
    let mut out = format!("pub const {name}: &[(&str, &str)] = &[\n");
    for f in files {
        let file = f
            .file_name()
            .and_then(|n| n.to_str())
            .expect("UTF-8 file name");
        let abs = f.canonicalize().expect("the file exists");
        let _ = writeln!(
            out,
            "    ({file:?}, include_str!({:?})),",
            abs.display().to_string()
        );
    }
    out.push_str("];\n");
    out
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let vehicles = root.join("vehicles");
    println!("cargo:rerun-if-changed={}", vehicles.display());
    println!("cargo:rerun-if-changed={}", vehicles.join("maps").display());
    let code = table("VEHICLES", &toml_files(&vehicles))
        + &table("MAPS", &toml_files(&vehicles.join("maps")));
    let out = Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"))
        .join("bundled_vehicles.rs");
    std::fs::write(out, code).expect("writing the bundled vehicle table");
}
