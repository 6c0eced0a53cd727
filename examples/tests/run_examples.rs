//! Run both examples on short settings: documented programs must keep compiling and running.

#[path = "../examples/diffusion_hybrid.rs"]
mod diffusion_hybrid;
#[path = "../examples/train_hybrid.rs"]
mod train_hybrid;

#[test]
fn examples_run() {
    std::env::set_var("AR_EXAMPLE_STEPS", "3000");
    diffusion_hybrid::main();
    train_hybrid::main();
}
