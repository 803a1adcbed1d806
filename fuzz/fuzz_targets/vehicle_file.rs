//! Vehicle files: any text loads into a valid vehicle or fails with one line.
#![no_main]
use libfuzzer_sys::fuzz_target;
use robosalmon::config::VehicleConfig;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A real path, so that a propeller file's relative table reference resolves.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/vehicles/v.toml");
    match VehicleConfig::from_text(&path, text, &[]) {
        Ok(cfg) => {
            VehicleConfig::from_text(&path, &cfg.resolved_toml(), &[])
                .expect("a loaded vehicle's resolved file loads again");
        }
        Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
    }
});
