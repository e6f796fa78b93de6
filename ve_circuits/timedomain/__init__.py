"""Time domain: the exact LTI kernel, source waveforms, time responses and energy balance."""
