//! `--set` strings on the shipped tendon vehicle: applied, or refused in one line.
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosalmon::config::VehicleConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/vehicles/tendon.toml");
    let base = std::fs::read_to_string(&path).expect("the shipped vehicle");
    // Up to three overrides, separated by NUL bytes in the input.
    let sets: Vec<String> = text.split('\0').take(3).map(str::to_string).collect();
    match VehicleConfig::from_text(&path, &base, &sets) {
        Ok(cfg) => {
            VehicleConfig::from_text(&path, &cfg.resolved_toml(), &[])
                .expect("an overridden vehicle's resolved file loads again");
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
