//! ARCHITECTURE.md stays true: every path it names in backticks exists.

#[test]
fn every_path_in_architecture_md_exists() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/ARCHITECTURE.md")).unwrap();
    let mut checked = 0;
    for (i, part) in text.split('`').enumerate() {
        let rooted = [
            "crates/", "tests/", "benches/", "scripts/", "sweeps/", "results/", ".ci/",
        ];
        if i % 2 == 1 && rooted.iter().any(|r| part.starts_with(r)) && !part.contains(' ') {
            let p = std::path::Path::new(root).join(part);
            assert!(
                p.exists(),
                "ARCHITECTURE.md names {part}, which does not exist"
            );
            checked += 1;
        }
    }
    assert!(checked >= 15, "only {checked} paths found");
}
