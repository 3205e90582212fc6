"""Pretrained source models and reference scores of hetero-suite."""
