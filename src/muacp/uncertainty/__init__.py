"""The three uncertainties of the paper: perception, communication and motion (Sec. IV-C)."""
