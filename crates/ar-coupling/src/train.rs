//! The train-model hybrid driver.
