"""The application: configs (Hydra), sweeps and the workflow's run index, storage, command lines.

The only layer that knows Hydra, OmegaConf and files.
"""
