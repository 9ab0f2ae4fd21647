name: malformed
motion: {type: sine, amplitude_deg: [1, 2
