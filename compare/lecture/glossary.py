"""One line per number on the page, in plain words first."""

__all__ = ["ENTRIES"]

ENTRIES = (
    ("missing energy", "the share of the reference's light that the method leaves out: 1 − its total "
                       "luminance / the reference's. 40 % means local shows 60 % of the light."),
    ("MSE", "mean squared difference of the linear pixel values: 0 is identical, grows with bright errors."),
    ("relMSE", "MSE of each pixel divided by its squared brightness (+ ε = 0.01): dark and bright regions "
               "count alike."),
    ("PSNR", "peak signal-to-noise ratio of the displayed (sRGB) images in dB: higher is closer; "
             "30 dB and up look alike to most viewers."),
    ("SSIM", "structural similarity of the displayed images, 0…1: 1 means the same local structure "
             "(edges, contrast)."),
    ("FLIP", "NVIDIA's perceptual difference, 0…1, as a viewer flipping between the two images would "
             "notice it (HDR-FLIP on the linear images)."),
    ("ΔE2000", "CIE colour difference per pixel, averaged: about 1 is just noticeable, above 5 clearly different."),
    ("reference's own noise", "MSE(a, b) / 4 for the reference's two independent halves a and b (each half the "
                              "samples): the expected error of their mean, the reference itself (each half's "
                              "variance σ² makes MSE(a, b) = 2σ², their mean's σ²/2). The same for relMSE. A "
                              "method whose MSE against the reference is within 3× that is "
                              "\"within the reference's noise\": closer than this reference can measure."),
    ("spp", "samples (rays from the eye) per pixel: Monte Carlo noise falls as 1/√spp."),
    ("EV", "exposure value: +1 EV doubles the displayed brightness, −1 halves it."),
)
