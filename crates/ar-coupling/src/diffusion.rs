//! The diffusion hybrid driver.
