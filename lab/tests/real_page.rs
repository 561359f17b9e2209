//! `eval real` measures the page as it runs: its sessions' test-time optimisation is the PWA's.

use ego4o_lab::eval::real::PAGE_OPTIMISE_ITERATIONS;

#[test]
fn eval_real_optimises_as_the_page_does() {
    let path = format!("{}/../www/app.js", env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(path).unwrap();
    let wanted = format!("const SESSION_OPTIMISE = {{ iterations: {PAGE_OPTIMISE_ITERATIONS} }};");
    assert!(page.contains(&wanted), "www/app.js does not say `{wanted}`: the page and `eval real` must run the same sessions");
}
