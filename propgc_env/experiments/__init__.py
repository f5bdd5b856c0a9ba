"""The paper's experiments (Sec. III), as functions returning data, and their plots."""
