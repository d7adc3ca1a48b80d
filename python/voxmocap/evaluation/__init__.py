"""Scoring skeletons against ground truth: the paper's metrics, the evaluation of a model on a
dataset, the single-sensor baseline it is compared with, and the report."""
