//! Hemodynamic metrics of periodic waveforms. SKELETON: the output helper replaces this.
