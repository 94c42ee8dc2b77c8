"""The paper's experiments, reproduced in MuJoCo."""
