//! The noise model training uses for real devices is the one `eval noise` fitted.

use ego4o::sensors::noise::NoiseModel;

#[test]
fn the_real_device_noise_model_is_the_fitted_one() {
    let path = format!("{}/../reports/noise.json", env!("CARGO_MANIFEST_DIR"));
    let report: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let fitted: NoiseModel = serde_json::from_value(report["fitted"].clone()).unwrap();
    assert_eq!(NoiseModel::real_devices(), fitted, "regenerate reports/noise.* with `eval noise` and copy its fitted model");
}
