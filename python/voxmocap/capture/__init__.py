"""The sensor path from Python, thin on the engine's capture layer (`_core`):

    sources     a source of synchronised frame sets from a string: "devices", a recording
                folder (recording.json) or a dataset folder (dataset.json); device listing
    recorder    recording a device source into .oni files until a time, a signal or its end
    simulated   the simulated Xtion driver pointed at a dataset folder, and a dataset turned
                into .oni files through it
    importing   a recording turned into a dataset folder that training and evaluation read
"""
