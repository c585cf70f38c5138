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

const decoded = new WeakMap();  // blob object -> its typed array (read-only to callers)

// A typed array from a blob written by the C++ side (html_report.cpp),
// decoded once per blob.
export function decode(blob) {
  if (!blob) return null;
  if (!decoded.has(blob)) decoded.set(blob, decodeBase64(blob));
  return decoded.get(blob);
}

function decodeBase64(blob) {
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
