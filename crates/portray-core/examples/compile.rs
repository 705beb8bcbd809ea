//! Compiles a scene file to `.csd` text on standard output (a debugging aid
//! for the core alone; users run `portray compile`).
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: compile SCENE.scn");
        std::process::exit(2);
    };
    match portray_core::scene::compile_file(std::path::Path::new(&path), &path) {
        Ok(scene) => print!(
            "{}",
            portray_core::csd::write_csd(&scene, std::env::current_dir().ok().as_deref())
        ),
        Err(error) => {
            eprintln!("{error}");
            std::process::exit(1);
        }
    }
}
