"""MAE and R3M pre-training, so users can build their own "SSv2 vs H2R" encoder pair."""
