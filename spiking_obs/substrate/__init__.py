"""The spiking substrate: neuron and synapse equations, liquids, input encoders, readouts, images."""
