"""The paper's studies built on the backends: loss of dynamics and derivation cost."""
