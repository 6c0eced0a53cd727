use super::*;

const BASE: &str = r#"
[grid]
cells = 20
length = 1.0
[physics]
model = "diffusion"
diffusion = 1.0
left_density = 1000.0
right_density = 1000.0
[method]
particle = "lattice-walkers"
continuum = "stochastic"
interface = 10
[time]
dt_fraction = 0.05
steps = 100
"#;

fn err(text: &str) -> String {
    match parse(text).and_then(|c| c.resolve()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.0,
    }
}

#[test]
fn base_resolves() {
    let s = parse(BASE).unwrap().resolve().unwrap();
    let System::Diffusion(d) = s else { panic!() };
    assert!((d.lambda() - 0.025).abs() < 1e-12);
    assert_eq!(d.layout.particle_cells, 0..10);
}

#[test]
fn errors_name_the_key() {
    let e = err(&BASE.replace("cells = 20", "cells = 20\ncelss = 3"));
    assert!(e.contains("grid.celss"), "{e}");
    assert!(!e.contains('\n'));
    let e = err(&BASE.replace("diffusion = 1.0\n", ""));
    assert!(e.contains("physics.diffusion"), "{e}");
    let e = err(&BASE.replace("cells = 20", "cells = 0"));
    assert!(e.contains("grid.cells"), "{e}");
    let e = err(&BASE.replace("diffusion = 1.0", "diffusion = -1.0"));
    assert!(e.contains("physics.diffusion"), "{e}");
    let e = err(&BASE.replace("dt_fraction = 0.05", "dt_fraction = 1.5"));
    assert!(
        e.starts_with("time.dt_fraction = 1.5") && e.contains("1/2"),
        "{e}"
    );
    let e = err(&BASE.replace("dt_fraction = 0.05", "dt = 0.01"));
    assert!(e.starts_with("time.dt = 0.01") && e.contains("1/2"), "{e}");
    let e = err(&BASE.replace("steps = 100", "steps = 0"));
    assert!(e.contains("time.steps"), "{e}");
    let e = err(&BASE.replace("lattice-walkers", "latice-walkers"));
    assert!(e.contains("latice-walkers"), "{e}");
    let e = err(&BASE.replace("left_density = 1000.0", "left_density = nan"));
    assert!(e.contains("physics.left_density"), "{e}");
}

/// The boundary and reaction keys: each error is one line naming the key.
#[test]
fn boundary_and_reaction_keys() {
    let walls = BASE
        .replace("left_density = 1000.0\n", "left_boundary = \"wall\"\n")
        .replace(
            "right_density = 1000.0\n",
            "right_boundary = \"wall\"\ninitial_density = 1000.0\n",
        );
    let System::Diffusion(d) = parse(&walls).unwrap().resolve().unwrap() else {
        panic!()
    };
    assert_eq!(d.boundaries, [Boundary::Wall; 2]);
    assert!(d.is_closed());
    let cases = [
        (
            walls.replace("initial_density = 1000.0\n", ""),
            "physics.initial_density is required",
        ),
        (
            walls.replace("initial_density = 1000.0", "initial_density = 1001.0"),
            "physics.initial_density = 1001",
        ),
        (
            walls.replace("left_boundary = \"wall\"", "left_boundary = \"periodic\""),
            "periodic is both ends or neither",
        ),
        (
            walls.replace("left_boundary = \"wall\"", "left_boundary = \"wal\""),
            "wal",
        ),
        (
            walls.replace(
                "initial_density = 1000.0",
                "initial_density = 1000.0\nleft_density = 5.0",
            ),
            "physics.left_density is given but physics.left_boundary = \"wall\"",
        ),
        (
            BASE.replace(
                "left_density = 1000.0\n",
                "left_density = 1000.0\ndegradation_rate = -1.0\n",
            ),
            "physics.degradation_rate = -1",
        ),
        (
            BASE.replace("right_density = 1000.0\n", ""),
            "missing key physics.right_density",
        ),
    ];
    for (text, want) in cases {
        let e = err(&text);
        assert!(e.contains(want), "{e} (wanted {want})");
        assert!(!e.contains('\n'), "{e}");
    }
    // With degradation no initial density is needed; a ring with creation and decay.
    let ring = walls.replace("\"wall\"", "\"periodic\"").replace(
        "initial_density = 1000.0",
        "creation_rate = 3000.0\ndegradation_rate = 3.0",
    );
    let System::Diffusion(d) = parse(&ring).unwrap().resolve().unwrap() else {
        panic!()
    };
    assert!(d.is_periodic() && !d.is_closed());
    assert_eq!(d.initial_profile(), vec![1000.0; 20]);
}
