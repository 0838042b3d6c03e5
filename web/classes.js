// The segment classes of the output contract (../shared/contracts/segmentation-output.md): label
// code, name, and the colour the view and the legend share. Slot 11 stands for label 255.

export const CLASSES = [
  { slot: 0, label: 0, name: 'Other structure', colour: '#8c8c8c' },
  { slot: 1, label: 1, name: 'Bottom', colour: '#3b6fd6' },
  { slot: 2, label: 2, name: 'Deck', colour: '#2fb3c9' },
  { slot: 3, label: 3, name: 'Outer side shell', colour: '#e0a21b' },
  { slot: 4, label: 4, name: 'Inner side', colour: '#8e5bd0' },
  { slot: 5, label: 5, name: 'Fore bulkhead', colour: '#40b04a' },
  { slot: 6, label: 6, name: 'Aft bulkhead', colour: '#9bd14a' },
  { slot: 7, label: 7, name: 'Hopper plate', colour: '#e8682c' },
  { slot: 8, label: 8, name: 'Webframe', colour: '#e23b5a' },
  { slot: 9, label: 9, name: 'Stringer deck', colour: '#f2e14c' },
  { slot: 10, label: 10, name: 'Longitudinal stiffener', colour: '#b9a48a' },
  { slot: 11, label: 255, name: 'Noise / removed', colour: '#4a4a55' },
];

/// report.json's hull keys, in label order: key k is label k + 1 (its name is CLASSES[k + 1].name).
export const HULL_KEYS = ['bottom', 'deck', 'outer_side_shell', 'inner_side', 'fore_bulkhead', 'aft_bulkhead', 'hopper'];

export function rgb(hex) {
  return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
}

/// Class slot of a per-point label code.
export function slotOf(label) {
  return label > 10 ? 11 : label;
}
