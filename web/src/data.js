// The report's data: one JSON document in <script id="coverpath-data">, its
// large arrays as little-endian binary in base64 ({dtype, count, base64}).

const kArrayTypes = {
  float32: Float32Array,
  float64: Float64Array,
  int32: Int32Array,
  uint32: Uint32Array,
  uint8: Uint8Array,
};

export function readData(doc = document) {
  const node = doc.getElementById('coverpath-data');
  if (!node) throw new Error('report.html: the data block #coverpath-data is missing');
  return JSON.parse(node.textContent);
}

// A typed array from a blob written by the C++ side (html_report.cpp).
export function decode(blob) {
  if (!blob) return null;
  const Type = kArrayTypes[blob.dtype];
  if (!Type) throw new Error(`report.html: unknown array type ${blob.dtype}`);
  const text = atob(blob.base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  const array = new Type(bytes.buffer, 0, bytes.length / Type.BYTES_PER_ELEMENT);
  if (array.length !== blob.count) {
    throw new Error(`report.html: array holds ${array.length} values, expected ${blob.count}`);
  }
  return array;
}
